//! The README's solver table says what the solver table of the code says: every built-in
//! solver has a row, in the same order, with the same exactness, and no row names a solver
//! the registry does not know (`osqp-qp` only with the `osqp` feature).

use handforce_solvers::registry::{Registry, BUILTIN};

/// `(name, exact)` of every row of the README's `## Solvers` table.
fn readme_rows() -> Vec<(String, bool)> {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let section = text.split("\n## Solvers\n").nth(1).expect("a Solvers section");
    section
        .lines()
        .skip_while(|l| !l.starts_with('|'))
        .take_while(|l| l.starts_with('|'))
        .skip(2)
        .map(|row| {
            let cells: Vec<&str> = row.split('|').map(str::trim).collect();
            let name = cells[1].split('`').nth(1).expect("a name in backticks").to_string();
            let exact = match cells[2] {
                "yes" => true,
                "no" => false,
                other => panic!("{name}: exact column {other:?}"),
            };
            (name, exact)
        })
        .collect()
}

#[test]
fn the_readme_solver_table_is_the_registry() {
    let rows = readme_rows();
    let registry = Registry::builtin();
    let documented: Vec<&(String, bool)> =
        rows.iter().filter(|(name, _)| cfg!(feature = "osqp") || name != "osqp-qp").collect();
    // a solver without its row: say which row to add (its name, exactness and description)
    for entry in registry.entries() {
        let exact = if entry.exact { "yes" } else { "no" };
        assert!(
            documented.iter().any(|(name, _)| name == entry.name),
            "README.md's `## Solvers` table has no row for `{0}`: add, in the registry's order,\n\
             | `{0}` | {exact} | {1} | (what it is for) |",
            entry.name,
            entry.description,
        );
    }
    assert_eq!(documented.len(), BUILTIN.len(), "rows {rows:?}");
    for ((name, exact), entry) in documented.iter().zip(registry.entries()) {
        assert_eq!(name, entry.name, "order of the rows");
        assert_eq!(*exact, entry.exact, "{name}: exact");
    }
    assert!(rows.iter().any(|(n, _)| n == "osqp-qp"), "the OSQP baseline is documented");
}
