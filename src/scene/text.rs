//! A small scanner over RON text that finds where a field's value is written, so that
//! validation errors point at a line and column, and `--set a.b=v` can patch the text before
//! parsing (the patched text is then checked exactly like the file).

use std::ops::Range;

/// Line and column (both 1-based) of a byte offset.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// Skips whitespace and comments from `i`; returns the next significant byte offset.
fn skip_trivia(b: &[u8], mut i: usize) -> usize {
    loop {
        while i < b.len() && b[i].is_ascii_whitespace() {
            i += 1;
        }
        if b[i..].starts_with(b"//") {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if b[i..].starts_with(b"/*") {
            // RON block comments nest.
            let mut depth = 0;
            while i < b.len() {
                if b[i..].starts_with(b"/*") {
                    depth += 1;
                    i += 2;
                } else if b[i..].starts_with(b"*/") {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
        } else {
            return i;
        }
    }
}

/// Skips a string or char literal starting at `i` (on its quote); returns the offset after it.
fn skip_quoted(b: &[u8], mut i: usize) -> usize {
    let q = b[i];
    i += 1;
    while i < b.len() && b[i] != q {
        if b[i] == b'\\' {
            i += 1;
        }
        i += 1;
    }
    (i + 1).min(b.len())
}

/// Skips one value starting at `i`; returns the offset just after it (before `,` or a closer).
fn skip_value(b: &[u8], mut i: usize) -> usize {
    let mut depth = 0usize;
    let mut last = i;
    while i < b.len() {
        let j = skip_trivia(b, i);
        if j >= b.len() {
            break;
        }
        i = j;
        match b[i] {
            b'"' | b'\'' => {
                i = skip_quoted(b, i);
                last = i;
            }
            b'(' | b'[' | b'{' => {
                depth += 1;
                i += 1;
            }
            b')' | b']' | b'}' => {
                if depth == 0 {
                    break;
                }
                depth -= 1;
                i += 1;
                last = i;
            }
            b',' if depth == 0 => break,
            _ => {
                i += 1;
                last = i;
            }
        }
    }
    last
}

/// Where one struct field is written.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FieldSpan {
    /// The field name's bytes.
    pub key: Range<usize>,
    /// The value's bytes.
    pub value: Range<usize>,
}

/// If the value at `i` is a struct (`Name(..)` or `(..)`), the offset just after its `(`.
fn struct_body(b: &[u8], i: usize) -> Option<usize> {
    let mut i = skip_trivia(b, i);
    while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
        i += 1;
    }
    let i = skip_trivia(b, i);
    (i < b.len() && b[i] == b'(').then_some(i + 1)
}

/// The fields of the struct body starting at `start` (just after its `(`), and the offset of
/// its closing `)`.
fn fields(b: &[u8], start: usize) -> (Vec<(String, FieldSpan)>, usize) {
    let mut out = Vec::new();
    let mut i = start;
    loop {
        i = skip_trivia(b, i);
        if i >= b.len() || b[i] == b')' {
            return (out, i);
        }
        let k0 = i;
        while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
            i += 1;
        }
        let k1 = i;
        i = skip_trivia(b, i);
        if k1 == k0 || i >= b.len() || b[i] != b':' {
            // Not a `name: value` struct (a tuple or malformed): stop; the parser will say why.
            return (out, skip_value(b, i));
        }
        let v0 = skip_trivia(b, i + 1);
        let v1 = skip_value(b, v0);
        let name = String::from_utf8_lossy(&b[k0..k1]).into_owned();
        out.push((
            name,
            FieldSpan {
                key: k0..k1,
                value: v0..v1,
            },
        ));
        i = skip_trivia(b, v1);
        if i < b.len() && b[i] == b',' {
            i += 1;
        }
    }
}

/// Finds the field at a dotted `path` (for example `tank.length`) in a RON document.
pub fn find_field(text: &str, path: &str) -> Option<FieldSpan> {
    let b = text.as_bytes();
    let mut body = struct_body(b, 0)?;
    let mut found = None;
    for part in path.split('.') {
        let (fs, _) = fields(b, body);
        let span = fs.into_iter().find(|(n, _)| n == part)?.1;
        body = struct_body(b, span.value.start).unwrap_or(usize::MAX);
        found = Some(span);
        if body == usize::MAX {
            body = b.len();
        }
    }
    found
}

/// Why a `--set` could not be applied to the text.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SetError {
    /// Not `FIELD=VALUE`.
    #[error("`{0}` is not FIELD=VALUE (for example spacing=0.0025)")]
    Syntax(String),
    /// The document has no struct to put the field in.
    #[error("cannot place `{0}`: the scene is not a RON struct")]
    NoStruct(String),
    /// The value is not one complete RON value, so it would swallow or break the file after it.
    #[error(
        "the value of `{0}` is not one complete RON value (an unclosed bracket or quote, a comma outside brackets, or a comment)"
    )]
    Value(String),
}

/// Whether `v` is one complete RON value: brackets balanced, quotes closed, no comma outside
/// brackets and no comment. Anything else, pasted into the file, would eat or break the text
/// after it and the parser would report the damage at a place in the file.
fn is_one_value(v: &str) -> bool {
    let b = v.as_bytes();
    let mut open = Vec::new();
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            q @ (b'"' | b'\'') => {
                i += 1;
                while i < b.len() && b[i] != q {
                    i += if b[i] == b'\\' { 2 } else { 1 };
                }
                if i >= b.len() {
                    return false;
                }
            }
            b'(' => open.push(b')'),
            b'[' => open.push(b']'),
            b'{' => open.push(b'}'),
            c @ (b')' | b']' | b'}') if open.pop() != Some(c) => return false,
            b',' if open.is_empty() => return false,
            b'/' if matches!(b.get(i + 1), Some(b'/' | b'*')) => return false,
            _ => {}
        }
        i += 1;
    }
    open.is_empty()
}

/// One applied `--set`: the patched text and where the edit sits, so that errors can be traced
/// to the `--set` that wrote the text or back to the file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct SetEdit {
    /// The patched text.
    pub text: String,
    /// The bytes of the unpatched text that were replaced (empty when the field was inserted).
    pub replaced: Range<usize>,
    /// The bytes of the patched text the `--set` wrote: its value, or the whole inserted field.
    pub written: Range<usize>,
    /// The bytes of the new value in the patched text.
    pub value: Range<usize>,
}

/// Applies one `path=value` override to the text: replaces the field's value, or adds the field
/// to its struct when the file leaves it at its default. Returns the patched text and the byte
/// range the new value occupies in it.
pub fn apply_set(text: &str, assignment: &str) -> Result<(String, Range<usize>), SetError> {
    apply_set_edit(text, assignment).map(|e| (e.text, e.value))
}

/// [`apply_set`], also saying which bytes the edit replaced and which it wrote.
pub(crate) fn apply_set_edit(text: &str, assignment: &str) -> Result<SetEdit, SetError> {
    let (path, value) = assignment
        .split_once('=')
        .map(|(p, v)| (p.trim(), v.trim()))
        .filter(|(p, v)| !p.is_empty() && !v.is_empty())
        .ok_or_else(|| SetError::Syntax(assignment.to_string()))?;
    if !path
        .split('.')
        .all(|p| !p.is_empty() && p.bytes().all(|c| c.is_ascii_alphanumeric() || c == b'_'))
    {
        return Err(SetError::Syntax(assignment.to_string()));
    }
    if !is_one_value(value) {
        return Err(SetError::Value(assignment.to_string()));
    }
    if let Some(span) = find_field(text, path) {
        let mut out = String::with_capacity(text.len() + value.len());
        out.push_str(&text[..span.value.start]);
        out.push_str(value);
        out.push_str(&text[span.value.end..]);
        let r = span.value.start..span.value.start + value.len();
        return Ok(SetEdit {
            text: out,
            replaced: span.value,
            written: r.clone(),
            value: r,
        });
    }
    // Insert `last: value,` into the deepest struct of the path that exists, nesting the rest.
    let parts: Vec<&str> = path.split('.').collect();
    let b = text.as_bytes();
    let mut body = struct_body(b, 0).ok_or_else(|| SetError::NoStruct(path.to_string()))?;
    let mut depth = 0;
    while depth + 1 < parts.len() {
        let (fs, _) = fields(b, body);
        match fs
            .into_iter()
            .find(|(n, _)| n == parts[depth])
            .and_then(|(_, s)| struct_body(b, s.value.start))
        {
            Some(inner) => {
                body = inner;
                depth += 1;
            }
            None => break,
        }
    }
    let mut insert = String::new();
    for p in &parts[depth..parts.len() - 1] {
        insert.push_str(p);
        insert.push_str(": (");
    }
    insert.push_str(parts[parts.len() - 1]);
    insert.push_str(": ");
    let vstart = body + insert.len();
    insert.push_str(value);
    for _ in depth..parts.len() - 1 {
        insert.push(')');
    }
    let written = body..body + insert.len();
    insert.push_str(", ");
    let mut out = String::with_capacity(text.len() + insert.len());
    out.push_str(&text[..body]);
    out.push_str(&insert);
    out.push_str(&text[body..]);
    Ok(SetEdit {
        text: out,
        replaced: body..body,
        written,
        value: vstart..vstart + value.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const DOC: &str = r#"// a scene
Scene(
    name: "x, (y)", /* a (nested /* comment */) */
    spacing: 0.005,
    tank: (length: 0.5, height: 0.3),
    end: Tn(2.0),
    snapshots: [Tn(0.5), Tn(1.0)],
)
"#;

    #[test]
    fn finds_fields_and_nested_fields() {
        let s = find_field(DOC, "spacing").unwrap();
        assert_eq!(&DOC[s.value.clone()], "0.005");
        assert_eq!(line_col(DOC, s.key.start), (4, 5));
        let t = find_field(DOC, "tank.height").unwrap();
        assert_eq!(&DOC[t.value], "0.3");
        assert_eq!(&DOC[find_field(DOC, "end").unwrap().value], "Tn(2.0)");
        assert_eq!(
            &DOC[find_field(DOC, "snapshots").unwrap().value],
            "[Tn(0.5), Tn(1.0)]"
        );
        assert_eq!(&DOC[find_field(DOC, "name").unwrap().value], "\"x, (y)\"");
        assert!(find_field(DOC, "missing").is_none());
        assert!(find_field(DOC, "tank.width").is_none());
    }

    #[test]
    fn set_replaces_or_inserts() {
        let (out, r) = apply_set(DOC, "spacing=0.001").unwrap();
        assert_eq!(&out[r], "0.001");
        assert_eq!(&out[find_field(&out, "spacing").unwrap().value], "0.001");
        let (out, _) = apply_set(DOC, "tank.length = 1.0").unwrap();
        assert_eq!(&out[find_field(&out, "tank.length").unwrap().value], "1.0");
        assert_eq!(&out[find_field(&out, "tank.height").unwrap().value], "0.3");
        let (out, r) = apply_set(DOC, "viscosity=0.0").unwrap();
        assert_eq!(&out[r], "0.0");
        assert_eq!(&out[find_field(&out, "viscosity").unwrap().value], "0.0");
        let (out, _) = apply_set(DOC, "column.width=0.1").unwrap();
        assert_eq!(&out[find_field(&out, "column.width").unwrap().value], "0.1");
        assert!(matches!(
            apply_set(DOC, "spacing"),
            Err(SetError::Syntax(_))
        ));
        assert!(matches!(apply_set(DOC, "a b=1"), Err(SetError::Syntax(_))));
        assert!(matches!(
            apply_set("[1, 2]", "a=1"),
            Err(SetError::NoStruct(_))
        ));
    }

    #[test]
    fn set_values_must_be_one_value() {
        for good in [
            "1e-3",
            "Tn(1.0)",
            "[Tn(0.5), Tn(1.0)]",
            "\"a, (b\"",
            "\"q\\\"\"",
            "'('",
        ] {
            assert!(is_one_value(good), "{good}");
        }
        for bad in [
            "Tn(1.0",
            "Tn(1.0))",
            "(]",
            "\"a",
            "\"a\\\"",
            "1, x: 2",
            "1 // c",
            "1 /* c */",
        ] {
            assert!(!is_one_value(bad), "{bad}");
            let set = format!("spacing={bad}");
            assert_eq!(apply_set(DOC, &set), Err(SetError::Value(set.clone())));
        }
    }

    #[test]
    fn scanner_survives_garbage() {
        for text in [
            "",
            "(",
            "Scene(",
            "Scene(a:",
            "Scene(a: [1, (2",
            "\"",
            "/*",
            "Scene(a: \"\\",
        ] {
            let _ = find_field(text, "a");
            let _ = apply_set(text, "a=1");
        }
    }
}
