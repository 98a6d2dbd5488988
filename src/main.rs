//! The `handforce` command line; see `handforce --help`.

/// Every heap allocation is counted (one relaxed atomic add each), so that `bench` rows can
/// say how many allocations happened inside each Newton solve's timed part.
#[global_allocator]
static ALLOCATOR: handforce_solvers::alloc_count::CountingAllocator = handforce_solvers::alloc_count::CountingAllocator;

fn main() {
    std::process::exit(handforce::cli::main());
}
