//! Precision and recall of a segmentation against truth labels (the classification of an `asbuilt synth`
//! scan, [`crate::base::label`] codes).
//!
//! Per structural class C (girder, each pier, foundation, terrain): recall = points of truth C labelled C
//! / points of truth C; precision = points of truth C labelled C / points labelled C, so every clutter point
//! (railing, lamp, vehicle, vegetation, mixed pixel, outlier) put into an element cloud counts against it.
//! Piers are numbered independently on both sides, so each found pier is matched to the truth pier it
//! shares most points with.

use super::code;
use crate::base::label;
use serde::Serialize;

/// One row of the table.
#[derive(Debug, Clone, Serialize)]
pub struct ClassScore {
    /// Truth element name (`girder`, `pier_2`, `foundation` — every footing —, `terrain`).
    pub class: String,
    /// Code of the class in the segmentation.
    pub code: u8,
    /// Points of the class in the truth.
    pub truth: usize,
    /// Points the segmentation gave the class.
    pub predicted: usize,
    /// Points of the class in both.
    pub correct: usize,
    /// `correct / predicted`, 0–1 (0 when nothing was predicted).
    pub precision: f64,
    /// `correct / truth`, 0–1.
    pub recall: f64,
}

/// Scores of every structural truth class, girder first, then piers, foundation, terrain.
pub fn compare(truth: &[u8], predicted: &[u8]) -> Vec<ClassScore> {
    assert_eq!(truth.len(), predicted.len(), "one truth label per point");
    let mut pairs: Vec<(u8, u8)> = vec![(label::GIRDER, code::GIRDER)];
    let max_truth_pier = truth.iter().filter_map(|&t| label::pier_number(t)).max().unwrap_or(0);
    let max_pred_pier = predicted.iter().filter_map(|&p| code::pier_of(p)).max().unwrap_or(0);
    // overlap[t][p]: points of truth pier t labelled as found pier p.
    let mut overlap = vec![vec![0usize; max_pred_pier + 1]; max_truth_pier + 1];
    for (&t, &p) in truth.iter().zip(predicted) {
        if let (Some(t), Some(k)) = (label::pier_number(t), code::pier_of(p)) {
            overlap[t][k] += 1;
        }
    }
    for (t, found) in overlap.iter().enumerate().skip(1) {
        let best = (1..=max_pred_pier).max_by_key(|&p| (found[p], std::cmp::Reverse(p))).filter(|&p| found[p] > 0);
        // A truth pier nothing was found for gets a code nothing carries: recall 0.
        pairs.push((label::pier(t), best.map_or(0, code::pier)));
    }
    // Segmentation labels every footing `foundation` (the clouds are split by position afterwards), so
    // the footings are scored as one class.
    pairs.push((label::FOUNDATION, code::FOUNDATION));
    pairs.push((label::TERRAIN, code::TERRAIN));
    let same = |t: u8, a: u8| if t == label::FOUNDATION { label::is_footing(a) } else { a == t };
    pairs
        .into_iter()
        .filter(|&(t, _)| truth.iter().any(|&a| same(t, a)))
        .map(|(t, p)| {
            let (mut nt, mut np, mut ok) = (0, 0, 0);
            for (&a, &b) in truth.iter().zip(predicted) {
                let (is_t, is_p) = (same(t, a), p != 0 && b == p);
                nt += is_t as usize;
                np += is_p as usize;
                ok += (is_t && is_p) as usize;
            }
            ClassScore {
                class: label::element_name(t).unwrap_or_else(|| format!("code {t}")),
                code: p,
                truth: nt,
                predicted: np,
                correct: ok,
                precision: if np > 0 { ok as f64 / np as f64 } else { 0.0 },
                recall: if nt > 0 { ok as f64 / nt as f64 } else { 0.0 },
            }
        })
        .collect()
}

/// The table as text, one class a line.
pub fn table(scores: &[ClassScore]) -> String {
    let mut s =
        format!("{:<12} {:>9} {:>9} {:>9} {:>9} {:>8}\n", "class", "truth", "found", "correct", "precision", "recall");
    for c in scores {
        s += &format!(
            "{:<12} {:>9} {:>9} {:>9} {:>8.2}% {:>7.2}%\n",
            c.class,
            c.truth,
            c.predicted,
            c.correct,
            100.0 * c.precision,
            100.0 * c.recall
        );
    }
    s
}
