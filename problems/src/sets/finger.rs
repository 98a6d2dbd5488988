//! (being written)
use crate::{InternalForceProblem, ProblemError};
/// placeholder
pub fn instances() -> Result<Vec<InternalForceProblem>, ProblemError> { Ok(Vec::new()) }
