//! The `handforce` command line; see `handforce --help`.

fn main() {
    std::process::exit(handforce::cli::main());
}
