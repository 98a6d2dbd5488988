//! `handforce hand`: write the hand file of a generated hand (n fingers of p phalanges with
//! the paper's joint and tendon pattern, [`handforce_problems::hand::generate`]) for
//! `handforce record --hand FILE` or for editing.
//!
//! ```
//! let dir = std::env::temp_dir().join(format!("handforce-doc-hand-{}", std::process::id()));
//! std::fs::create_dir_all(&dir).unwrap();
//! let hand = handforce::hand::write_hand(4, 2, &dir.join("hand4.toml")).unwrap();
//! assert_eq!(hand.fingers.len(), 4);
//! assert!(handforce::hand::write_hand(1, 3, &dir.join("bad.toml")).is_err());
//! # std::fs::remove_dir_all(&dir).unwrap();
//! ```

use std::path::Path;

use handforce_problems::hand::{generate, Hand};

use crate::Error;

/// Write the hand file of `fingers` fingers (2..=10) of `phalanges` phalanges (2..=4) to
/// `out` (atomically), after checking that it reads back, validates and builds as
/// [`Hand::from_toml_str`] does for every hand file; returns the hand. Counts out of range
/// are [`Error::Problem`] naming `fingers` or `phalanges`; nothing is written then.
pub fn write_hand(fingers: usize, phalanges: usize, out: &Path) -> Result<Hand, Error> {
    let text = generate::generate_toml(fingers, phalanges).map_err(handforce_problems::ProblemError::from)?;
    let hand = Hand::from_toml_str(&text)?;
    handforce_problems::io::write_atomic(out, text.as_bytes()).map_err(|e| Error::io(out, e))?;
    Ok(hand)
}
