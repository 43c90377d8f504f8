//! The committed reference of the Python composer wrappers is what `rl::Composed` does today.

#[allow(dead_code)]
#[path = "../examples/composed_fixture.rs"]
mod fixture;

#[test]
fn the_python_composers_reference_is_composeds_output() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../python/tests/fixtures/composed.csv");
    let committed = std::fs::read_to_string(&path).unwrap();
    assert!(
        committed == fixture::fixture(),
        "{} is out of date: cargo run --release -p rl --example composed_fixture > {}",
        path.display(),
        path.display()
    );
}
