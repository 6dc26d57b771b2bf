//! The binary `.vtu` body: every array zlib-compressed in VTK's blocks (`vtkZLibDataCompressor`,
//! UInt64 block header) and base64-encoded inline, as ParaView writes with `format="binary"`.
//!
//! Inline base64 rather than raw appended data: vtkio 0.7.0-rc2, the tests' Rust reader, cannot
//! read `encoding="raw"` (the code for it sits behind a feature its manifest does not declare).
//! Base64 costs a third more bytes, and the files stay within 40 B per particle all the same.

use std::io::{self, Write};

use flate2::Compression;
use flate2::write::ZlibEncoder;
use rayon::prelude::*;

use super::Snapshot;
use super::vtk::{VTK_VERTEX, write_head, write_tail};

/// Uncompressed bytes per compressed block: VTK's own default.
pub const BLOCK_SIZE: usize = 32 * 1024;

/// Values per rayon task when packing: enough that the task overhead does not show.
const PACK_MIN: usize = 4096;

/// Particles from which the arrays are encoded one after another: past ~30 blocks per array the
/// blocks keep both threads busy, and the raw arrays held at once drop from 43 to 12 B per particle.
const ONE_ARRAY_AT_A_TIME: usize = 1 << 16;

/// Input bytes per rayon task when base64-encoding; a multiple of 3, so chunks encode alone.
const BASE64_CHUNK: usize = 3 * 16 * 1024;

/// One array of the file, in file order (see [`Array::ALL`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Array {
    Points,
    Connectivity,
    Offsets,
    Types,
    Velocity,
    Density,
    Pressure,
    Kind,
    FreeSurface,
}

impl Array {
    /// Every array: one in `<Points>`, three in `<Cells>`, then the point data.
    const ALL: [Array; 9] = [
        Array::Points,
        Array::Connectivity,
        Array::Offsets,
        Array::Types,
        Array::Velocity,
        Array::Density,
        Array::Pressure,
        Array::Kind,
        Array::FreeSurface,
    ];

    /// The `Name` attribute.
    fn name(self) -> &'static str {
        match self {
            Array::Points => "Points",
            Array::Connectivity => "connectivity",
            Array::Offsets => "offsets",
            Array::Types => "types",
            Array::Velocity => "velocity",
            Array::Density => "density",
            Array::Pressure => "pressure",
            Array::Kind => "kind",
            Array::FreeSurface => "free_surface",
        }
    }

    /// Components per particle; points and velocity are 3D (z = 0), as ParaView expects.
    fn components(self) -> usize {
        match self {
            Array::Points | Array::Velocity => 3,
            _ => 1,
        }
    }

    /// The VTK type for `n` particles: Int32 cell indices while they fit, as they are half the
    /// size of Int64 ones even compressed.
    fn vtk_type(self, n: usize) -> &'static str {
        match self {
            Array::Points | Array::Velocity | Array::Density | Array::Pressure => "Float32",
            Array::Connectivity | Array::Offsets if wide_indices(n) => "Int64",
            Array::Connectivity | Array::Offsets => "Int32",
            Array::Types | Array::Kind | Array::FreeSurface => "UInt8",
        }
    }

    /// The little-endian values of this array for `snap`.
    fn bytes(self, snap: &Snapshot) -> Vec<u8> {
        let n = snap.len();
        match self {
            Array::Points => pack(n, |i| xy0(snap.position[i])),
            Array::Velocity => pack(n, |i| xy0(snap.velocity[i])),
            Array::Density => pack(n, |i| (snap.density[i] as f32).to_le_bytes()),
            Array::Pressure => pack(n, |i| (snap.pressure[i] as f32).to_le_bytes()),
            Array::Connectivity => indices(n, 0),
            Array::Offsets => indices(n, 1),
            Array::Types => vec![VTK_VERTEX; n],
            Array::Kind => pack(n, |i| [snap.kind[i].code()]),
            Array::FreeSurface => pack(n, |i| [u8::from(snap.free_surface[i])]),
        }
    }
}

/// True when cell indices up to `n` do not fit Int32.
fn wide_indices(n: usize) -> bool {
    n > i32::MAX as usize
}

/// `first, first + 1, …` (`n` values), Int32 or Int64 as [`Array::vtk_type`] says.
fn indices(n: usize, first: usize) -> Vec<u8> {
    if wide_indices(n) {
        pack(n, |i| ((i + first) as i64).to_le_bytes())
    } else {
        pack(n, |i| ((i + first) as i32).to_le_bytes())
    }
}

/// A 2D vector as three Float32 (x, y, 0).
fn xy0(v: glam::DVec2) -> [u8; 12] {
    let mut out = [0; 12];
    out[..4].copy_from_slice(&(v.x as f32).to_le_bytes());
    out[4..8].copy_from_slice(&(v.y as f32).to_le_bytes());
    out
}

/// The `W` bytes of each of `n` values, in parallel.
fn pack<const W: usize>(n: usize, value: impl Fn(usize) -> [u8; W] + Sync) -> Vec<u8> {
    let mut out = vec![0u8; n * W];
    out.par_chunks_mut(W)
        .enumerate()
        .with_min_len(PACK_MIN)
        .for_each(|(i, o)| o.copy_from_slice(&value(i)));
    out
}

/// Writes `snap` as a binary VTK UnstructuredGrid; lengths are checked by the caller.
pub fn write_binary_to(w: &mut dyn Write, snap: &Snapshot) -> io::Result<()> {
    let n = snap.len();
    let encode = |a: &Array| encode_array(&a.bytes(snap));
    // A small snapshot has one block per array, so its arrays are encoded in parallel; a large one
    // one array at a time (each in parallel blocks), holding one raw array instead of all nine.
    let encoded: Vec<String> = if n >= ONE_ARRAY_AT_A_TIME {
        Array::ALL.iter().map(encode).collect()
    } else {
        Array::ALL.par_iter().map(encode).collect()
    };
    let arrays: Vec<(Array, String)> = Array::ALL.into_iter().zip(encoded).collect();
    let (points, rest) = arrays.split_at(1);
    let (cells, point_data) = rest.split_at(3);

    write_head(w, snap, Some("vtkZLibDataCompressor"))?;
    writeln!(w, "      <Points>")?;
    write_arrays(w, points, n)?;
    writeln!(w, "      </Points>")?;
    writeln!(w, "      <Cells>")?;
    write_arrays(w, cells, n)?;
    writeln!(w, "      </Cells>")?;
    writeln!(
        w,
        r#"      <PointData Scalars="pressure" Vectors="velocity">"#
    )?;
    write_arrays(w, point_data, n)?;
    writeln!(w, "      </PointData>")?;
    write_tail(w)
}

/// Writes encoded arrays as inline binary `DataArray` elements.
fn write_arrays(w: &mut dyn Write, arrays: &[(Array, String)], n: usize) -> io::Result<()> {
    for (a, text) in arrays {
        // No whitespace around the base64: readers index into the text by character counts.
        writeln!(
            w,
            r#"        <DataArray type="{}" Name="{}" NumberOfComponents="{}" format="binary">{text}</DataArray>"#,
            a.vtk_type(n),
            a.name(),
            a.components()
        )?;
    }
    Ok(())
}

/// `raw` as VTK stores a compressed array inline: base64 of the block header, then base64 of the
/// concatenated zlib streams (two separately padded pieces, as VTK writes and reads them).
pub fn encode_array(raw: &[u8]) -> String {
    let blocks: Vec<Vec<u8>> = raw.par_chunks(BLOCK_SIZE).map(compress).collect();
    let header = block_header(raw.len(), &blocks);
    let mut text = base64(&header);
    text.push_str(&base64(&blocks.concat()));
    text
}

/// One block as a zlib stream, at the fastest level: snapshots are written often.
fn compress(block: &[u8]) -> Vec<u8> {
    let mut e = ZlibEncoder::new(Vec::with_capacity(block.len() / 2), Compression::fast());
    e.write_all(block).expect("writing to a Vec cannot fail");
    e.finish().expect("writing to a Vec cannot fail")
}

/// VTK's UInt64 compression header: [blocks, block size, last block size, compressed sizes…].
fn block_header(raw_len: usize, blocks: &[Vec<u8>]) -> Vec<u8> {
    // VTK writes 0 for a full last block and reads either 0 or the true size; vtkio reads only
    // the true size (0 loses the last block), so the true size is written.
    let last = match raw_len % BLOCK_SIZE {
        0 if raw_len > 0 => BLOCK_SIZE,
        r => r,
    };
    [blocks.len(), BLOCK_SIZE, last]
        .into_iter()
        .chain(blocks.iter().map(Vec::len))
        .flat_map(|v| (v as u64).to_le_bytes())
        .collect()
}

/// Standard base64 (RFC 4648, padded), in parallel chunks.
fn base64(bytes: &[u8]) -> String {
    let mut out = vec![0u8; bytes.len().div_ceil(3) * 4];
    out.par_chunks_mut(BASE64_CHUNK / 3 * 4)
        .zip(bytes.par_chunks(BASE64_CHUNK))
        .for_each(|(o, b)| base64_into(b, o));
    String::from_utf8(out).expect("base64 is ASCII")
}

/// Encodes `src` into `dst`, which holds exactly 4 characters per started 3 bytes.
fn base64_into(src: &[u8], dst: &mut [u8]) {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    for (s, d) in src.chunks(3).zip(dst.chunks_mut(4)) {
        let byte = |k: usize| u32::from(s.get(k).copied().unwrap_or(0));
        let v = byte(0) << 16 | byte(1) << 8 | byte(2);
        for (k, c) in d.iter_mut().enumerate() {
            *c = ALPHABET[(v >> (18 - 6 * k)) as usize & 63];
        }
        // One missing byte pads the last character, two the last two.
        for c in &mut d[s.len() + 1..] {
            *c = b'=';
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read;

    /// Decodes standard padded base64; a plain reference, independent of the encoder above.
    fn unbase64(text: &str) -> Vec<u8> {
        let value = |c: u8| match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            _ => panic!("not base64: {c}"),
        };
        let mut out = Vec::new();
        for quad in text.as_bytes().chunks(4) {
            let pad = quad.iter().filter(|&&c| c == b'=').count();
            let v = quad[..4 - pad]
                .iter()
                .enumerate()
                .fold(0u32, |v, (k, &c)| v | u32::from(value(c)) << (18 - 6 * k));
            out.extend_from_slice(&v.to_be_bytes()[1..4 - pad]);
        }
        out
    }

    /// Splits what [`encode_array`] wrote back into the header numbers and the original bytes.
    fn decode_array(text: &str) -> (Vec<u64>, Vec<u8>) {
        let blocks = u64::from_le_bytes(unbase64(&text[..12])[..8].try_into().unwrap());
        let header_chars = (8 * (3 + blocks as usize)).div_ceil(3) * 4;
        let header: Vec<u64> = unbase64(&text[..header_chars])
            .chunks(8)
            .map(|c| u64::from_le_bytes(c.try_into().unwrap()))
            .collect();
        let data = unbase64(&text[header_chars..]);
        let mut raw = Vec::new();
        let mut at = 0;
        for &size in &header[3..] {
            let stream = &data[at..at + size as usize];
            flate2::read::ZlibDecoder::new(stream)
                .read_to_end(&mut raw)
                .unwrap();
            at += size as usize;
        }
        assert_eq!(at, data.len(), "bytes after the last block");
        (header, raw)
    }

    #[test]
    fn base64_matches_rfc_4648_vectors() {
        let cases = [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ];
        for (plain, coded) in cases {
            assert_eq!(base64(plain.as_bytes()), coded, "{plain:?}");
        }
        // Across the parallel chunk boundaries, every byte value.
        let long: Vec<u8> = (0..BASE64_CHUNK * 3 + 7).map(|i| (i * 7) as u8).collect();
        assert_eq!(unbase64(&base64(&long)), long);
    }

    #[test]
    fn compressed_blocks_round_trip_with_a_true_header() {
        // A partial last block, a full one, a single short one.
        for len in [BLOCK_SIZE * 3 + 1000, BLOCK_SIZE * 2, 5] {
            let raw: Vec<u8> = (0..len)
                .map(|i| (i % 251) as u8 ^ (i / 4096) as u8)
                .collect();
            let (header, back) = decode_array(&encode_array(&raw));
            let blocks = len.div_ceil(BLOCK_SIZE) as u64;
            assert_eq!(
                header[..3],
                [
                    blocks,
                    BLOCK_SIZE as u64,
                    match len % BLOCK_SIZE {
                        0 => BLOCK_SIZE as u64,
                        r => r as u64,
                    }
                ]
            );
            assert_eq!(header.len() as u64, 3 + blocks);
            assert_eq!(back, raw, "length {len}");
        }
    }

    #[test]
    fn an_empty_array_has_no_block() {
        let (header, raw) = decode_array(&encode_array(&[]));
        assert_eq!(header, [0, BLOCK_SIZE as u64, 0]);
        assert!(raw.is_empty());
    }

    /// The base64 text of the `DataArray` named `name`.
    fn text_of<'a>(xml: &'a str, name: &str) -> &'a str {
        let body = &xml[xml.find(&format!(r#"Name="{name}""#)).expect(name)..];
        &body[body.find('>').unwrap() + 1..body.find("</DataArray>").unwrap()]
    }

    #[test]
    fn every_array_decodes_to_the_snapshot_values() {
        use crate::ecs::components::Kind;
        use glam::DVec2;
        let snap = Snapshot {
            time: 0.125,
            position: vec![DVec2::new(0.1, 0.2), DVec2::new(1.0 / 3.0, -4.0)],
            velocity: vec![DVec2::new(1.5, -2.0), DVec2::new(1e-3, 7.0)],
            density: vec![1000.0 + 1.0 / 3.0, 999.5],
            pressure: vec![12.5, -3.0],
            kind: vec![Kind::Wall, Kind::Ghost],
            free_surface: vec![true, false],
            ..Snapshot::default()
        };
        let mut out = Vec::new();
        write_binary_to(&mut out, &snap).unwrap();
        let xml = String::from_utf8(out).unwrap();
        assert!(xml.contains(r#"header_type="UInt64" compressor="vtkZLibDataCompressor""#));
        assert!(
            xml.contains(r#"format="ascii">0.125</DataArray>"#),
            "exact time"
        );
        let raw = |name: &str| decode_array(text_of(&xml, name)).1;
        let f32s = |name: &str| -> Vec<f32> {
            raw(name)
                .chunks(4)
                .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
                .collect()
        };
        let i32s = |name: &str| -> Vec<i32> {
            raw(name)
                .chunks(4)
                .map(|c| i32::from_le_bytes(c.try_into().unwrap()))
                .collect()
        };
        let third = (1.0f64 / 3.0) as f32;
        assert_eq!(f32s("Points"), [0.1, 0.2, 0.0, third, -4.0, 0.0]);
        assert_eq!(f32s("velocity"), [1.5, -2.0, 0.0, 1e-3, 7.0, 0.0]);
        assert_eq!(f32s("density"), [(1000.0 + 1.0f64 / 3.0) as f32, 999.5]);
        assert_eq!(f32s("pressure"), [12.5, -3.0]);
        assert_eq!(i32s("connectivity"), [0, 1]);
        assert_eq!(i32s("offsets"), [1, 2]);
        assert_eq!(raw("types"), [VTK_VERTEX; 2]);
        assert_eq!(raw("kind"), [1, 2]);
        assert_eq!(raw("free_surface"), [1, 0]);
    }

    #[test]
    fn an_empty_snapshot_is_a_valid_file() {
        let mut out = Vec::new();
        write_binary_to(&mut out, &Snapshot::default()).unwrap();
        let xml = String::from_utf8(out).unwrap();
        assert!(xml.contains(r#"NumberOfPoints="0" NumberOfCells="0""#));
        assert_eq!(xml.matches(r#"format="binary""#).count(), 9);
        assert!(decode_array(text_of(&xml, "Points")).1.is_empty());
    }

    #[test]
    fn cell_indices_are_int32_until_they_overflow() {
        assert_eq!(Array::Connectivity.vtk_type(1000), "Int32");
        assert_eq!(Array::Offsets.vtk_type(i32::MAX as usize), "Int32");
        assert_eq!(Array::Offsets.vtk_type(i32::MAX as usize + 1), "Int64");
        let raw = indices(3, 1);
        assert_eq!(raw, [1, 0, 0, 0, 2, 0, 0, 0, 3, 0, 0, 0]);
    }

    #[test]
    fn a_large_snapshot_encoded_array_by_array_decodes_to_its_values() {
        use crate::ecs::components::Kind;
        use glam::DVec2;
        let n = ONE_ARRAY_AT_A_TIME + 5;
        let x = |i: usize| DVec2::new(i as f64 * 1e-3, -(i as f64) * 2e-3);
        let snap = Snapshot {
            position: (0..n).map(x).collect(),
            velocity: (0..n).map(|i| x(i) * 3.0).collect(),
            density: (0..n).map(|i| 1000.0 + i as f64 * 0.25).collect(),
            pressure: (0..n).map(|i| i as f64).collect(),
            kind: (0..n).map(|i| [Kind::Fluid, Kind::Wall][i % 2]).collect(),
            free_surface: (0..n).map(|i| i % 3 == 0).collect(),
            ..Snapshot::default()
        };
        let mut out = Vec::new();
        write_binary_to(&mut out, &snap).unwrap();
        let xml = String::from_utf8(out).unwrap();
        let raw = |name: &str| decode_array(text_of(&xml, name)).1;
        let f32_at = |bytes: &[u8], k: usize| {
            f32::from_le_bytes(bytes[4 * k..4 * k + 4].try_into().unwrap())
        };
        let (points, pressure) = (raw("Points"), raw("pressure"));
        assert_eq!(points.len(), 12 * n);
        let last = n - 1;
        assert_eq!(f32_at(&points, 3 * last + 1), x(last).y as f32);
        assert_eq!(f32_at(&pressure, last), last as f32);
        assert_eq!(raw("kind")[last - 1], Kind::Wall.code());
        assert_eq!(raw("free_surface")[..4], [1, 0, 0, 1]);
        let offsets = raw("offsets");
        assert_eq!(
            i32::from_le_bytes(offsets[4 * last..].try_into().unwrap()),
            n as i32
        );
    }
}
