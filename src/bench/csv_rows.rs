//! `bench.csv`: one row per (solver, instance), written through the `csv` crate.

use handforce_problems::Status;
use serde::Serialize;

use super::BenchRecord;

/// The columns of `bench.csv`, in order.
pub const CSV_COLUMNS: [&str; 18] = [
    "set",
    "instance",
    "index",
    "dim",
    "len",
    "solver",
    "status",
    "objective",
    "gap",
    "max_violation",
    "min_margin",
    "iterations",
    "setup_seconds",
    "solve_seconds",
    "after_seconds",
    "tolerance",
    "allocations",
    "passes",
];

/// One row of `bench.csv`: the [`BenchRecord`] without y, the flop rate and the barrier
/// count; reals in Rust's `{:e}` form, a missing value an empty field.
#[derive(Serialize)]
struct CsvRow<'a> {
    set: &'a str,
    instance: &'a str,
    index: usize,
    dim: usize,
    len: usize,
    solver: &'a str,
    status: Status,
    #[serde(serialize_with = "sci")]
    objective: f64,
    #[serde(serialize_with = "sci")]
    gap: f64,
    #[serde(serialize_with = "sci")]
    max_violation: f64,
    #[serde(serialize_with = "sci")]
    min_margin: f64,
    iterations: usize,
    #[serde(serialize_with = "sci")]
    setup_seconds: f64,
    #[serde(serialize_with = "sci")]
    solve_seconds: f64,
    #[serde(serialize_with = "sci")]
    after_seconds: f64,
    #[serde(serialize_with = "sci_or_empty")]
    tolerance: Option<f64>,
    allocations: Option<u64>,
    passes: Option<usize>,
}

impl<'a> From<&'a BenchRecord> for CsvRow<'a> {
    fn from(r: &'a BenchRecord) -> Self {
        Self {
            set: &r.set,
            instance: &r.instance,
            index: r.index,
            dim: r.dim,
            len: r.len,
            solver: &r.solver,
            status: r.status,
            objective: r.objective,
            gap: r.gap,
            max_violation: r.max_violation,
            min_margin: r.min_margin,
            iterations: r.iterations,
            setup_seconds: r.setup_seconds,
            solve_seconds: r.solve_seconds,
            after_seconds: r.after_seconds,
            tolerance: r.tolerance,
            allocations: r.allocations,
            passes: r.passes,
        }
    }
}

fn sci<S: serde::Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    s.collect_str(&format_args!("{v:e}"))
}

fn sci_or_empty<S: serde::Serializer>(v: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
    match v {
        Some(v) => sci(v, s),
        None => s.serialize_none(),
    }
}

/// Records as CSV (RFC 4180 through the `csv` crate: names with commas or quotes are
/// quoted; one row per (solver, instance); y omitted), the header from `CsvRow`'s fields.
pub fn records_csv(records: &[BenchRecord]) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    if records.is_empty() {
        // serialize writes the header with the first row
        w.write_record(CSV_COLUMNS).expect("writing to memory");
    }
    for r in records {
        w.serialize(CsvRow::from(r)).expect("writing to memory");
    }
    String::from_utf8(w.into_inner().expect("writing to memory")).expect("the fields are UTF-8")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(set: &str, instance: &str) -> BenchRecord {
        BenchRecord {
            set: set.into(),
            instance: instance.into(),
            index: 0,
            dim: 2,
            len: 4,
            constraints: 3,
            solver: "newton-ls".into(),
            status: Status::Optimal,
            objective: 1.5,
            gap: 0.0,
            max_violation: 0.0,
            min_margin: 0.25,
            iterations: 3,
            setup_seconds: 1e-6,
            solve_seconds: 2e-6,
            after_seconds: 0.0,
            tolerance: None,
            allocations: Some(0),
            flops: None,
            passes: None,
            y: vec![0.0, 1.0],
        }
    }

    #[test]
    fn csv_quotes_names_with_commas_and_quotes() {
        let text = records_csv(&[record("my,set", "a \"quoted\" name")]);
        let mut r = csv::Reader::from_reader(text.as_bytes());
        assert_eq!(r.headers().unwrap().iter().collect::<Vec<_>>(), CSV_COLUMNS);
        let row = r.records().next().unwrap().unwrap();
        assert_eq!(&row[0], "my,set");
        assert_eq!(&row[1], "a \"quoted\" name");
        assert_eq!(&row[6], "optimal");
        assert_eq!(row[7].parse::<f64>().unwrap(), 1.5);
    }

    #[test]
    fn csv_rows_keep_the_columns_and_number_forms() {
        let mut with_tolerance = record("s", "i");
        with_tolerance.tolerance = Some(1e-8);
        with_tolerance.after_seconds = 3e-6;
        let text = records_csv(&[record("s", "i"), with_tolerance]);
        assert_eq!(
            text,
            format!(
                "{}\n\
                 s,i,0,2,4,newton-ls,optimal,1.5e0,0e0,0e0,2.5e-1,3,1e-6,2e-6,0e0,,0,\n\
                 s,i,0,2,4,newton-ls,optimal,1.5e0,0e0,0e0,2.5e-1,3,1e-6,2e-6,3e-6,1e-8,0,\n",
                CSV_COLUMNS.join(",")
            )
        );
        assert_eq!(records_csv(&[]), format!("{}\n", CSV_COLUMNS.join(",")));
    }

    #[test]
    fn status_serialises_in_snake_case() {
        let v = serde_json::to_value(record("s", "i")).unwrap();
        assert_eq!(v["status"], "optimal");
        let mut r = record("s", "i");
        r.status = Status::MaxIterations;
        assert_eq!(serde_json::to_value(r).unwrap()["status"], "max_iterations");
    }
}
