//! Reads a `.vtu` written by `write_vtu` back with the independent Rust VTK reader `vtkio`, so
//! the files are known to parse as VTK XML UnstructuredGrid with nothing but the Rust toolchain.
//! (tests/vtk_meshio.rs does the same with Python's meshio; it runs only when asked for.)

use std::path::Path;

use glam::DVec2;
use sph_ecs::app::simulation::Simulation;
use sph_ecs::ecs::components::Kind;
use sph_ecs::output::{Snapshot, vtk::write_vtu};
use sph_ecs::scene::load;
use vtkio::model::{Attribute, CellType, DataSet, Piece, UnstructuredGridPiece, VertexNumbers};
use vtkio::{IOBuffer, Vtk};

/// The point-data arrays the writer promises, in file order.
const ARRAYS: [&str; 5] = ["velocity", "density", "pressure", "kind", "free_surface"];

/// Writes `snap` to a temporary `.vtu` and returns the one inline piece vtkio reads from it.
fn write_and_read(snap: &Snapshot) -> UnstructuredGridPiece {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("snap.vtu");
    write_vtu(&path, snap).unwrap();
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

/// The values of the point-data array `name`, which must hold `components` Float64 per point.
fn f64_array(piece: &UnstructuredGridPiece, name: &str, components: usize) -> Vec<f64> {
    let a = array(piece, name, components);
    match &a.data {
        IOBuffer::F64(v) => v.clone(),
        other => panic!("{name} is read as {}, not Float64", buffer_type(other)),
    }
}

/// The values of the point-data array `name`, which must hold one Int32 per point.
fn i32_array(piece: &UnstructuredGridPiece, name: &str) -> Vec<i32> {
    match &array(piece, name, 1).data {
        IOBuffer::I32(v) => v.clone(),
        other => panic!("{name} is read as {}, not Int32", buffer_type(other)),
    }
}

/// The element type of `b` (e.g. `F64`), without its values.
fn buffer_type(b: &IOBuffer) -> String {
    let debug = format!("{b:?}");
    debug.split('(').next().unwrap_or_default().to_string()
}

/// The point-data array `name`, checked for its component count and length.
fn array<'a>(
    piece: &'a UnstructuredGridPiece,
    name: &str,
    components: usize,
) -> &'a vtkio::model::DataArray {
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
    a
}

/// Asserts `got == want`; names the first differing entry instead of dumping every value.
fn assert_same<T: PartialEq + std::fmt::Debug>(what: &str, got: &[T], want: &[T]) {
    assert_eq!(got.len(), want.len(), "{what}: number of values");
    if let Some(i) = (0..got.len()).find(|&i| got[i] != want[i]) {
        panic!("{what}[{i}]: read {:?}, wrote {:?}", got[i], want[i]);
    }
}

/// Asserts that what vtkio reads back from the written file is `snap`, value for value.
fn assert_round_trip(snap: &Snapshot) {
    let n = snap.len();
    let piece = write_and_read(snap);
    assert_eq!(piece.num_points(), n, "points");

    // Positions and velocities are written as 3D with z = 0; `{}` on f64 round-trips exactly.
    let flat = |v: &[DVec2]| -> Vec<f64> { v.iter().flat_map(|p| [p.x, p.y, 0.0]).collect() };
    match &piece.points {
        IOBuffer::F64(p) => assert_same("positions", p, &flat(&snap.position)),
        other => panic!("points are read as {}, not Float64", buffer_type(other)),
    }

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
    let velocity = f64_array(&piece, "velocity", 3);
    assert_same("velocity", &velocity, &flat(&snap.velocity));
    assert_same("density", &f64_array(&piece, "density", 1), &snap.density);
    assert_same(
        "pressure",
        &f64_array(&piece, "pressure", 1),
        &snap.pressure,
    );
    let kind: Vec<i32> = snap.kind.iter().map(|k| i32::from(k.code())).collect();
    assert_same("kind", &i32_array(&piece, "kind"), &kind);
    let free: Vec<i32> = snap.free_surface.iter().map(|&f| i32::from(f)).collect();
    assert_same("free_surface", &i32_array(&piece, "free_surface"), &free);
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
    assert_round_trip(&snap);
}

#[test]
fn vtkio_reads_awkward_values_exactly() {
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
    assert_round_trip(&snap);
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
    assert_round_trip(&snap);
}
