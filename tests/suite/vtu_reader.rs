//! Reads `.vtu` files written by `write_vtu` back with the independent Rust VTK reader `vtkio`, so
//! the files are known to parse as VTK XML UnstructuredGrid with nothing but the Rust toolchain:
//! the binary default (zlib, base64) and ASCII. (tests/suite/vtk_meshio.rs does the same with Python's
//! meshio; it runs only when asked for.)

use std::path::Path;

use glam::DVec2;
use sph_ecs::app::simulation::Simulation;
use sph_ecs::ecs::components::Kind;
use sph_ecs::output::Snapshot;
use sph_ecs::output::vtk::{VtkFormat, write_vtu};
use sph_ecs::scene::load;
use vtkio::model::{Attribute, CellType, DataSet, Piece, UnstructuredGridPiece, VertexNumbers};
use vtkio::{IOBuffer, Vtk};

/// The point-data arrays the writer promises, in file order.
const ARRAYS: [&str; 5] = ["velocity", "density", "pressure", "kind", "free_surface"];

/// Both formats, the default first.
const FORMATS: [VtkFormat; 2] = [VtkFormat::Binary, VtkFormat::Ascii];

/// Writes `snap` to a temporary `.vtu` and returns the one inline piece vtkio reads from it.
fn write_and_read(snap: &Snapshot, format: VtkFormat) -> UnstructuredGridPiece {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("snap.vtu");
    write_vtu(&path, snap, format).unwrap();
    let vtk = Vtk::import(&path).unwrap_or_else(|e| panic!("vtkio cannot read the file: {e:?}"));
    let DataSet::UnstructuredGrid { mut pieces, .. } = vtk.data else {
        panic!("the file is not read as an UnstructuredGrid");
    };
    assert_eq!(pieces.len(), 1, "pieces");
    match pieces.pop().unwrap() {
        Piece::Inline(piece) => *piece,
        other => panic!("piece is not inline: {other:?}"),
    }
}

/// The real values of `b`, which must be Float32 in a binary file and Float64 in an ASCII one.
fn reals(what: &str, b: &IOBuffer, format: VtkFormat) -> Vec<f64> {
    match (format, b) {
        (VtkFormat::Binary, IOBuffer::F32(v)) => v.iter().map(|&x| f64::from(x)).collect(),
        (VtkFormat::Ascii, IOBuffer::F64(v)) => v.clone(),
        _ => panic!("{what} is read as {} in a {format:?} file", buffer_type(b)),
    }
}

/// The integer values of `b`, which must be UInt8 in a binary file and Int32 in an ASCII one.
fn flags(what: &str, b: &IOBuffer, format: VtkFormat) -> Vec<i64> {
    match (format, b) {
        (VtkFormat::Binary, IOBuffer::U8(v)) => v.iter().map(|&x| i64::from(x)).collect(),
        (VtkFormat::Ascii, IOBuffer::I32(v)) => v.iter().map(|&x| i64::from(x)).collect(),
        _ => panic!("{what} is read as {} in a {format:?} file", buffer_type(b)),
    }
}

/// What a file of `format` must hold for the value `x`: x itself in ASCII (`{}` on f64
/// round-trips exactly), its Float32 rounding in binary.
fn stored(x: f64, format: VtkFormat) -> f64 {
    match format {
        VtkFormat::Binary => f64::from(x as f32),
        VtkFormat::Ascii => x,
    }
}

/// The element type of `b` (e.g. `F64`), without its values.
fn buffer_type(b: &IOBuffer) -> String {
    let debug = format!("{b:?}");
    debug.split('(').next().unwrap_or_default().to_string()
}

/// The point-data array `name`, checked for its component count and length.
fn array<'a>(piece: &'a UnstructuredGridPiece, name: &str, components: usize) -> &'a IOBuffer {
    // vtkio drops an array it cannot parse (e.g. a wrong value count) instead of failing, so a
    // missing name is the symptom of a malformed array.
    let a = piece
        .data
        .point
        .iter()
        .find_map(|at| match at {
            Attribute::DataArray(a) if a.name == name => Some(a),
            _ => None,
        })
        .unwrap_or_else(|| panic!("no readable point array {name}"));
    assert_eq!(a.num_comp(), components, "{name} components");
    assert_eq!(
        a.data.len(),
        components * piece.num_points(),
        "{name} values"
    );
    &a.data
}

/// Asserts `got == want`; names the first differing entry instead of dumping every value.
fn assert_same<T: PartialEq + std::fmt::Debug>(what: &str, got: &[T], want: &[T]) {
    assert_eq!(got.len(), want.len(), "{what}: number of values");
    if let Some(i) = (0..got.len()).find(|&i| got[i] != want[i]) {
        panic!("{what}[{i}]: read {:?}, wrote {:?}", got[i], want[i]);
    }
}

/// Asserts that what vtkio reads back from the file written in `format` is `snap`, value for
/// value (to Float32 rounding in binary).
fn assert_round_trip(snap: &Snapshot, format: VtkFormat) {
    let n = snap.len();
    let piece = write_and_read(snap, format);
    assert_eq!(piece.num_points(), n, "points");

    // Positions and velocities are written as 3D with z = 0.
    let flat = |v: &[DVec2]| -> Vec<f64> {
        v.iter()
            .flat_map(|p| [p.x, p.y, 0.0])
            .map(|x| stored(x, format))
            .collect()
    };
    let scalars = |v: &[f64]| -> Vec<f64> { v.iter().map(|&x| stored(x, format)).collect() };
    let positions = reals("points", &piece.points, format);
    assert_same("positions", &positions, &flat(&snap.position));

    // One vertex cell per particle.
    match &piece.cells.cell_verts {
        VertexNumbers::XML {
            connectivity,
            offsets,
        } => {
            assert_same(
                "connectivity",
                connectivity,
                &(0..n as u64).collect::<Vec<_>>(),
            );
            assert_same("offsets", offsets, &(1..=n as u64).collect::<Vec<_>>());
        }
        other => panic!("cells are not in XML form: {other:?}"),
    }
    assert_same("cell types", &piece.cells.types, &vec![CellType::Vertex; n]);

    let names: Vec<&str> = piece.data.point.iter().map(Attribute::name).collect();
    assert_eq!(names, ARRAYS, "point arrays");
    let real = |name: &str, components| reals(name, array(&piece, name, components), format);
    assert_same("velocity", &real("velocity", 3), &flat(&snap.velocity));
    assert_same("density", &real("density", 1), &scalars(&snap.density));
    assert_same("pressure", &real("pressure", 1), &scalars(&snap.pressure));
    let flag = |name: &str| flags(name, array(&piece, name, 1), format);
    let kind: Vec<i64> = snap.kind.iter().map(|k| i64::from(k.code())).collect();
    assert_same("kind", &flag("kind"), &kind);
    let free: Vec<i64> = snap.free_surface.iter().map(|&f| i64::from(f)).collect();
    assert_same("free_surface", &flag("free_surface"), &free);
}

/// The snapshot of the paper's dam break after `steps` time steps.
fn dam_break_after(steps: usize) -> Snapshot {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/dambreak.ron");
    // At the paper's threshold (0.99 ρ0) hardly any particle is flagged early in the run; at
    // ρ0 the thinning front is, so the file holds both flag values.
    let sets = ["free_surface=DensityThreshold(1.0)".to_string()];
    let scene = load(&path, &sets).unwrap().scene;
    let mut sim = Simulation::new(&scene);
    for _ in 0..steps {
        sim.step().expect("healthy step");
    }
    sim.snapshot()
}

#[test]
fn vtkio_reads_a_short_dam_break_run() {
    let snap = dam_break_after(200);
    // The run must have produced every kind of value, or the comparison would prove little.
    for kind in [Kind::Fluid, Kind::Wall, Kind::Ghost] {
        assert!(snap.kind.contains(&kind), "no {kind:?} particle");
    }
    assert!(snap.free_surface.contains(&true) && snap.free_surface.contains(&false));
    assert!(
        snap.velocity.iter().any(|v| v.length() > 1e-3),
        "nothing moves"
    );
    assert!(snap.pressure.iter().any(|&p| p != 0.0), "no pressure");
    for format in FORMATS {
        assert_round_trip(&snap, format);
    }
    // The binary default's size budget (issue 12): 40 B per particle; 18 when this was written.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("snap.vtu");
    write_vtu(&path, &snap, VtkFormat::default()).unwrap();
    let per_particle = std::fs::metadata(&path).unwrap().len() as f64 / snap.len() as f64;
    assert!(per_particle <= 40.0, "{per_particle:.1} B per particle");
}

#[test]
fn vtkio_reads_awkward_values_exactly_or_to_float32() {
    // Non-round, negative, tiny and huge values: any loss of precision or sign shows.
    let kinds = [Kind::Fluid, Kind::Wall, Kind::Ghost];
    let mut snap = Snapshot {
        time: 0.0505,
        tn: 0.5,
        ..Snapshot::default()
    };
    for i in 0..12 {
        let f = i as f64;
        snap.position
            .push(DVec2::new(0.1 * f + 1.0 / 3.0, 0.05 * f * f - 0.2));
        snap.velocity
            .push(DVec2::new(0.7 * f - 2.0, 1.0 / (f + 1.0) * 1e-300));
        snap.density.push(1000.0 + 0.37 * f - 1e-9 * f * f);
        snap.pressure
            .push(9810.0 * (0.55 - 0.05 * f) * 1e20_f64.powf(f / 11.0));
        snap.kind.push(kinds[i % 3]);
        snap.free_surface.push(i % 4 == 0);
    }
    for format in FORMATS {
        assert_round_trip(&snap, format);
    }
}

#[test]
fn vtkio_reads_a_single_particle() {
    let snap = Snapshot {
        position: vec![DVec2::new(0.25, 0.125)],
        velocity: vec![DVec2::new(-1.5, 3.0)],
        density: vec![998.2],
        pressure: vec![-12.75],
        kind: vec![Kind::Fluid],
        free_surface: vec![true],
        ..Snapshot::default()
    };
    for format in FORMATS {
        assert_round_trip(&snap, format);
    }
}

#[test]
fn vtkio_reads_arrays_of_many_blocks() {
    // 3 × 8192 particles: the Float32 and Int32 arrays fill their last 32 KiB block exactly,
    // the case where VTK's header may say 0 for the last block's size.
    let n = 3 * 8192;
    let kinds = [Kind::Fluid, Kind::Wall, Kind::Ghost];
    let mut snap = Snapshot::default();
    for i in 0..n {
        let f = i as f64;
        snap.position
            .push(DVec2::new((f * 0.618).fract(), f / n as f64));
        snap.velocity
            .push(DVec2::new((f * 0.1).sin(), (f * 0.3).cos()));
        snap.density.push(1000.0 + (f * 0.7).sin());
        snap.pressure.push(9810.0 * (f * 0.01).cos());
        snap.kind.push(kinds[i % 3]);
        snap.free_surface.push(i % 5 == 0);
    }
    for format in FORMATS {
        assert_round_trip(&snap, format);
    }
}

#[test]
#[ignore = "a timing: cargo test --release --test suite -- vtu_reader:: --ignored --nocapture"]
fn one_million_particles_write_quickly_and_small() {
    let n = 1_000_000;
    // A lattice of 1000 × 1000 with smooth fields, like a resolved tank.
    let mut snap = Snapshot::default();
    for i in 0..n {
        let (x, y) = ((i % 1000) as f64 * 1e-3, (i / 1000) as f64 * 1e-3);
        snap.position
            .push(DVec2::new(x + 1e-5 * (7.0 * y).sin(), y));
        snap.velocity
            .push(DVec2::new((3.0 * x).sin() * y, (2.0 * y).cos() * 0.1));
        snap.density
            .push(1000.0 + 0.5 * (1.0 - y) + 1e-3 * (x * 40.0).sin());
        snap.pressure.push(9810.0 * (1.0 - y) + (x * 17.0).cos());
        snap.kind
            .push(if i % 97 == 0 { Kind::Wall } else { Kind::Fluid });
        snap.free_surface.push(y > 0.995);
    }
    let dir = tempfile::tempdir().unwrap();
    for format in FORMATS {
        let path = dir.path().join(format!("{format:?}.vtu"));
        let start = std::time::Instant::now();
        write_vtu(&path, &snap, format).unwrap();
        let seconds = start.elapsed().as_secs_f64();
        let bytes = std::fs::metadata(&path).unwrap().len();
        println!(
            "{format:?}: {n} particles, {:.1} B per particle, written in {seconds:.2} s on {} threads",
            bytes as f64 / n as f64,
            rayon::current_num_threads()
        );
    }
}
