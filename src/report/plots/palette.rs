//! Fixed colours: one per solver in every plot of a report, and a cycle for unnamed series.

use handforce_solvers::registry::{SolverEntry, PALETTE};
use plotters::style::RGBColor;

/// Fixed colours: the same solver has the same colour in every plot of a report. A solver
/// of the registry has the palette colour of its position in the table
/// ([`handforce_solvers::registry::PALETTE`]); other names (outside answers, say) take the
/// palette colours after the table's, in the order they are first named.
#[derive(Debug, Clone)]
pub struct Palette {
    map: Vec<(String, RGBColor)>,
}

/// Colours of unnamed series (tendons, contacts), cycled: Tableau 10 and two darker hues, so
/// that the twelve connections of the paper's hand all differ.
pub(crate) const SERIES_COLOURS: [RGBColor; 12] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
    RGBColor(57, 59, 121),
    RGBColor(140, 109, 49),
];

impl Palette {
    /// A palette for `solvers` (duplicates ignored), with the colours of `entries`.
    pub fn new<'s>(solvers: impl IntoIterator<Item = &'s str>, entries: &[SolverEntry]) -> Self {
        let mut map: Vec<(String, RGBColor)> = Vec::new();
        let mut extra = 0usize;
        for s in solvers {
            if map.iter().any(|(n, _)| n == s) {
                continue;
            }
            let k = entries.iter().position(|e| e.name == s).unwrap_or_else(|| {
                extra += 1;
                entries.len() + extra - 1
            });
            let [r, g, b] = PALETTE[k % PALETTE.len()];
            map.push((s.to_string(), RGBColor(r, g, b)));
        }
        Self { map }
    }

    /// The colour of `solver` (grey if it was not named when the palette was built).
    pub fn color(&self, solver: &str) -> RGBColor {
        self.map.iter().find(|(n, _)| n == solver).map(|(_, c)| *c).unwrap_or(RGBColor(160, 160, 160))
    }

    /// The colour as `#rrggbb`, for HTML.
    pub fn hex(&self, solver: &str) -> String {
        let RGBColor(r, g, b) = self.color(solver);
        format!("#{r:02x}{g:02x}{b:02x}")
    }
}

/// The k-th colour of the cycle used for unnamed series.
pub(crate) fn series_colour(k: usize) -> RGBColor {
    SERIES_COLOURS[k % SERIES_COLOURS.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn palette_is_fixed() {
        let entries = handforce_solvers::registry::BUILTIN;
        let a = Palette::new(["clarabel-socp", "mine", "newton-ls"], entries);
        let b = Palette::new(["newton-ls", "clarabel-socp"], entries);
        assert_eq!(a.color("newton-ls"), b.color("newton-ls"));
        assert_eq!(a.color("clarabel-socp"), b.color("clarabel-socp"));
        assert_ne!(a.color("mine"), a.color("newton-ls"));
        assert_eq!(a.hex("newton-ls"), "#0072b2");
    }
}
