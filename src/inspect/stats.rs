//! Deviation statistics in the fields of the reference report (Geomagic Control X "3D Compare"), plus
//! percentiles, mean |d| and the USIBD level-of-accuracy bands; histograms.
//!
//! Inputs are signed deviations in metres with each point's own tolerance (a whole-bridge figure mixes
//! classes: a girder point is judged at ±30 mm, a terrain point at ±100 mm). Outputs are millimetres.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Slack of the tolerance test, m: a point *at* the tolerance is in tolerance, and coordinates stored
/// in 10 µm steps must not fall out by a rounding of 10⁻¹⁷ m.
pub const TOLERANCE_SLACK: f64 = 1e-9;

/// Share of points in the USIBD LOA bands of |deviation|, percent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct LoaBands {
    /// 0–1 mm.
    pub loa50_pct: f64,
    /// Over 1 up to 5 mm.
    pub loa40_pct: f64,
    /// Over 5 up to 15 mm.
    pub loa30_pct: f64,
    /// Over 15 up to 50 mm.
    pub loa20_pct: f64,
    /// Over 50 mm.
    pub loa10_pct: f64,
}

impl LoaBands {
    /// The level of accuracy these shares reach at 95 % confidence (USIBD states LOA at 2σ): the finest
    /// band whose upper limit covers at least 95 % of the points.
    pub fn level(&self) -> &'static str {
        let shares = [self.loa50_pct, self.loa40_pct, self.loa30_pct, self.loa20_pct];
        let mut covered = 0.0;
        for (share, name) in shares.iter().zip(["LOA50", "LOA40", "LOA30", "LOA20"]) {
            covered += share;
            if covered >= 95.0 - 1e-9 {
                return name;
            }
        }
        "LOA10"
    }
}

/// Statistics of a set of compared points, millimetres unless named otherwise.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Stats {
    /// Points compared.
    pub count: u64,
    /// Smallest signed deviation.
    pub min_mm: f64,
    /// Largest signed deviation.
    pub max_mm: f64,
    /// Mean signed deviation.
    pub avg_mm: f64,
    /// Root mean square of the signed deviations.
    pub rms_mm: f64,
    /// Population standard deviation (about the mean).
    pub std_dev_mm: f64,
    /// Population variance, mm².
    pub var_mm2: f64,
    /// Mean of the positive deviations ("+Avg"; points outside / in front of the model); 0 when none.
    pub pos_avg_mm: f64,
    /// Mean of the negative deviations ("−Avg"; inside / behind); 0 when none.
    pub neg_avg_mm: f64,
    /// Points with a positive deviation.
    pub pos_count: u64,
    /// Points with a negative deviation.
    pub neg_count: u64,
    /// Within ± the point's tolerance (boundary included).
    pub in_tol_pct: f64,
    /// Outside it: over + under.
    pub out_tol_pct: f64,
    /// Above + tolerance.
    pub over_tol_pct: f64,
    /// Below − tolerance.
    pub under_tol_pct: f64,
    /// Points within ± their tolerance.
    pub in_tol_count: u64,
    /// Points above + their tolerance.
    pub over_tol_count: u64,
    /// Points below − their tolerance.
    pub under_tol_count: u64,
    /// 5th nearest-rank percentile of the signed deviation.
    pub p5_mm: f64,
    /// Median (50th nearest-rank percentile) of the signed deviation.
    pub p50_mm: f64,
    /// 95th nearest-rank percentile of the signed deviation.
    pub p95_mm: f64,
    /// 99th nearest-rank percentile of the signed deviation.
    pub p99_mm: f64,
    /// Mean |deviation| (the thesis' "average gap distance" is instead the mean of |+Avg| and |−Avg|).
    pub mean_abs_mm: f64,
    /// Shares of the points in the USIBD level-of-accuracy bands.
    pub loa: LoaBands,
}

/// One column of the statistics tables, the page's appendix and statistics.csv alike, so the two list the
/// same figures in the same order.
pub struct Column {
    /// The heading people read (the reference report's wording).
    pub heading: &'static str,
    /// The CSV column: the report.json field.
    pub field: &'static str,
    /// The figure.
    pub value: fn(&Stats) -> f64,
}

/// The columns after the point count, in the reference report's order, then percentiles and LOA bands.
pub const COLUMNS: [Column; 22] = [
    Column { heading: "Min", field: "min_mm", value: |s| s.min_mm },
    Column { heading: "Max", field: "max_mm", value: |s| s.max_mm },
    Column { heading: "Avg", field: "avg_mm", value: |s| s.avg_mm },
    Column { heading: "RMS", field: "rms_mm", value: |s| s.rms_mm },
    Column { heading: "Std Dev", field: "std_dev_mm", value: |s| s.std_dev_mm },
    Column { heading: "Var (mm²)", field: "var_mm2", value: |s| s.var_mm2 },
    Column { heading: "+Avg", field: "pos_avg_mm", value: |s| s.pos_avg_mm },
    Column { heading: "−Avg", field: "neg_avg_mm", value: |s| s.neg_avg_mm },
    Column { heading: "In Tol %", field: "in_tol_pct", value: |s| s.in_tol_pct },
    Column { heading: "Out Tol %", field: "out_tol_pct", value: |s| s.out_tol_pct },
    Column { heading: "Over Tol %", field: "over_tol_pct", value: |s| s.over_tol_pct },
    Column { heading: "Under Tol %", field: "under_tol_pct", value: |s| s.under_tol_pct },
    Column { heading: "p5", field: "p5_mm", value: |s| s.p5_mm },
    Column { heading: "p50", field: "p50_mm", value: |s| s.p50_mm },
    Column { heading: "p95", field: "p95_mm", value: |s| s.p95_mm },
    Column { heading: "p99", field: "p99_mm", value: |s| s.p99_mm },
    Column { heading: "mean |d|", field: "mean_abs_mm", value: |s| s.mean_abs_mm },
    Column { heading: "LOA50 %", field: "loa50_pct", value: |s| s.loa.loa50_pct },
    Column { heading: "LOA40 %", field: "loa40_pct", value: |s| s.loa.loa40_pct },
    Column { heading: "LOA30 %", field: "loa30_pct", value: |s| s.loa.loa30_pct },
    Column { heading: "LOA20 %", field: "loa20_pct", value: |s| s.loa.loa20_pct },
    Column { heading: "LOA10 %", field: "loa10_pct", value: |s| s.loa.loa10_pct },
];

/// Where a deviation lies against its tolerance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Within ± the tolerance (boundary included).
    In,
    /// Above + the tolerance: the scan in front of the model surface.
    Over,
    /// Below − the tolerance: the scan behind the model surface.
    Under,
}

/// Judges a deviation `d` against `± tol` (metres).
pub fn verdict(d: f64, tol: f64) -> Verdict {
    if d > tol + TOLERANCE_SLACK {
        Verdict::Over
    } else if d < -tol - TOLERANCE_SLACK {
        Verdict::Under
    } else {
        Verdict::In
    }
}

/// Statistics of `(deviation m, tolerance m)` pairs; `None` when there are none.
pub fn compute(points: &[(f64, f64)]) -> Option<Stats> {
    if points.is_empty() {
        return None;
    }
    let n = points.len() as f64;
    let mm = |v: f64| v * 1000.0;
    let (mut min, mut max, mut sum, mut sum2, mut sum_abs) = (f64::INFINITY, f64::NEG_INFINITY, 0.0, 0.0, 0.0);
    let (mut pos, mut neg, mut pos_n, mut neg_n) = (0.0, 0.0, 0u64, 0u64);
    let (mut over, mut under) = (0u64, 0u64);
    let mut loa = [0u64; 5];
    for &(d, tol) in points {
        min = min.min(d);
        max = max.max(d);
        sum += d;
        sum2 += d * d;
        sum_abs += d.abs();
        if d > 0.0 {
            pos += d;
            pos_n += 1;
        } else if d < 0.0 {
            neg += d;
            neg_n += 1;
        }
        match verdict(d, tol) {
            Verdict::Over => over += 1,
            Verdict::Under => under += 1,
            Verdict::In => {}
        }
        loa[loa_band(d)] += 1;
    }
    let avg = sum / n;
    let var = points.iter().map(|&(d, _)| (d - avg) * (d - avg)).sum::<f64>() / n;
    let mut sorted: Vec<f64> = points.iter().map(|p| p.0).collect();
    let pct = |count: u64| 100.0 * count as f64 / n;
    let count = points.len() as u64;
    let inside = count - over - under;
    Some(Stats {
        count,
        min_mm: mm(min),
        max_mm: mm(max),
        avg_mm: mm(avg),
        rms_mm: mm((sum2 / n).sqrt()),
        std_dev_mm: mm(var.sqrt()),
        var_mm2: var * 1e6,
        pos_avg_mm: if pos_n > 0 { mm(pos / pos_n as f64) } else { 0.0 },
        neg_avg_mm: if neg_n > 0 { mm(neg / neg_n as f64) } else { 0.0 },
        pos_count: pos_n,
        neg_count: neg_n,
        in_tol_pct: pct(inside),
        out_tol_pct: pct(over + under),
        over_tol_pct: pct(over),
        under_tol_pct: pct(under),
        in_tol_count: inside,
        over_tol_count: over,
        under_tol_count: under,
        p5_mm: mm(percentile(&mut sorted, 5.0)),
        p50_mm: mm(percentile(&mut sorted, 50.0)),
        p95_mm: mm(percentile(&mut sorted, 95.0)),
        p99_mm: mm(percentile(&mut sorted, 99.0)),
        mean_abs_mm: mm(sum_abs / n),
        loa: LoaBands {
            loa50_pct: pct(loa[0]),
            loa40_pct: pct(loa[1]),
            loa30_pct: pct(loa[2]),
            loa20_pct: pct(loa[3]),
            loa10_pct: pct(loa[4]),
        },
    })
}

/// USIBD band of |d|: 0 = LOA50 (≤ 1 mm) … 4 = LOA10 (> 50 mm).
fn loa_band(d: f64) -> usize {
    let a = d.abs();
    [0.001, 0.005, 0.015, 0.050].iter().position(|&lim| a <= lim + TOLERANCE_SLACK).unwrap_or(4)
}

/// Nearest-rank percentile `q` (0–100) of `v` (reordered in place; linear time, no full sort).
pub fn percentile(v: &mut [f64], q: f64) -> f64 {
    let k = ((q / 100.0) * (v.len() - 1) as f64).round() as usize;
    *v.select_nth_unstable_by(k.min(v.len() - 1), f64::total_cmp).1
}

/// A histogram of signed deviations over a range that follows the data, with the points beyond counted
/// apart: bins spanning ± twice the tolerance put a scan whose deviations lie within ±3 mm into one or
/// two bars, so the range is set by the data ([`histogram`]) and the tolerance is marked on it instead.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Histogram {
    /// Lower edge of the first bin, mm: at or below the 0.5th percentile and 0, on a multiple of the bin.
    pub lo_mm: f64,
    /// Upper edge of the last bin, mm: at or above the 99.5th percentile and 0.
    pub hi_mm: f64,
    /// Width of a bin, mm: 1, 2, 2.5 or 5 times a power of ten.
    pub bin_mm: f64,
    /// Points per bin, from `lo_mm` upwards.
    pub counts: Vec<u64>,
    /// Points below `lo_mm`.
    pub below: u64,
    /// Points above `hi_mm`.
    pub above: u64,
}

/// Share of the points in each tail that the histogram's range may leave out, percent: robust limits, so
/// a few mixed pixels 400 mm off do not squeeze the noise into one bar.
const TAIL_PCT: f64 = 0.5;

/// The smallest round step (1, 2, 2.5 or 5 × 10^k) of at least `w`: bin widths, axis ticks.
pub(crate) fn round_step(w: f64) -> f64 {
    let decade = 10f64.powi(w.log10().floor() as i32);
    [1.0, 2.0, 2.5, 5.0, 10.0].iter().map(|m| m * decade).find(|&b| b >= w * (1.0 - 1e-12)).unwrap_or(10.0 * decade)
}

/// Histogram of `deviations` (m; reordered) in `bins` bins: from the 0.5th to the 99.5th percentile and
/// 0, widened by a tenth each way, centred, on round bin edges. Without points, ± twice `tol` (m).
pub fn histogram(deviations: &mut [f64], tol: f64, bins: usize) -> Histogram {
    let bins = bins.max(1);
    let (lo, hi) = if deviations.is_empty() {
        (-2.0 * tol, 2.0 * tol)
    } else {
        (percentile(deviations, TAIL_PCT).min(0.0), percentile(deviations, 100.0 - TAIL_PCT).max(0.0))
    };
    let (lo, hi) = (lo * 1000.0, hi * 1000.0);
    let pad = 0.1 * (hi - lo).max(0.01);
    // Centred on the data, on a multiple of the bin; the next round width when that misses an end.
    let mid = (lo + hi) / 2.0;
    let mut width = round_step((hi - lo + 2.0 * pad) / bins as f64);
    let starts = |w: f64| ((mid - bins as f64 * w / 2.0) / w).round() * w;
    while starts(width) > lo - pad || starts(width) + bins as f64 * width < hi + pad {
        width = round_step(width * 1.01);
    }
    let (first, last) = (starts(width), starts(width) + bins as f64 * width);
    let mut h = Histogram { lo_mm: first, hi_mm: last, bin_mm: width, counts: vec![0; bins], below: 0, above: 0 };
    for d in deviations.iter().map(|d| d * 1000.0) {
        if d < first {
            h.below += 1;
        } else if d > last {
            h.above += 1;
        } else {
            let k = (((d - first) / width) as usize).min(bins - 1);
            h.counts[k] += 1;
        }
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-9
    }

    #[test]
    fn hand_computed_figures() {
        // Deviations −40, −10, 0, 10, 20, 60 mm at ±30 mm.
        let d = [-0.040, -0.010, 0.0, 0.010, 0.020, 0.060];
        let s = compute(&d.map(|d| (d, 0.030))).unwrap();
        assert_eq!(s.count, 6);
        assert!(close(s.min_mm, -40.0) && close(s.max_mm, 60.0));
        assert!(close(s.avg_mm, 40.0 / 6.0), "{}", s.avg_mm);
        let ms = (1600.0 + 100.0 + 0.0 + 100.0 + 400.0 + 3600.0) / 6.0;
        assert!(close(s.rms_mm, f64::sqrt(ms)));
        assert!(close(s.var_mm2, ms - (40.0f64 / 6.0).powi(2)));
        assert!(close(s.std_dev_mm, s.var_mm2.sqrt()));
        assert!(close(s.pos_avg_mm, 30.0) && close(s.neg_avg_mm, -25.0));
        assert_eq!((s.pos_count, s.neg_count), (3, 2));
        assert_eq!((s.in_tol_count, s.over_tol_count, s.under_tol_count), (4, 1, 1));
        assert!(close(s.in_tol_pct, 400.0 / 6.0) && close(s.out_tol_pct, 200.0 / 6.0));
        assert!(close(s.over_tol_pct, 100.0 / 6.0) && close(s.under_tol_pct, 100.0 / 6.0));
        assert!(close(s.mean_abs_mm, 140.0 / 6.0));
        // Nearest rank over 6 sorted values: p50 → index round(2.5) = 3 (10 mm), p5 → 0, p95/p99 → 5.
        assert!(close(s.p50_mm, 10.0) && close(s.p5_mm, -40.0) && close(s.p95_mm, 60.0) && close(s.p99_mm, 60.0));
        // LOA bands: 0 → 50; 10, 10, 20, 40, 60 → 30, 30, 20, 20, 10.
        assert!(close(s.loa.loa50_pct, 100.0 / 6.0) && close(s.loa.loa40_pct, 0.0));
        assert!(
            close(s.loa.loa30_pct, 200.0 / 6.0)
                && close(s.loa.loa20_pct, 200.0 / 6.0)
                && close(s.loa.loa10_pct, 100.0 / 6.0)
        );
    }

    #[test]
    fn loa_level_is_the_finest_band_covering_95_percent() {
        let bands = |b: [f64; 5]| LoaBands {
            loa50_pct: b[0],
            loa40_pct: b[1],
            loa30_pct: b[2],
            loa20_pct: b[3],
            loa10_pct: b[4],
        };
        assert_eq!(bands([95.0, 5.0, 0.0, 0.0, 0.0]).level(), "LOA50");
        assert_eq!(bands([60.0, 34.0, 6.0, 0.0, 0.0]).level(), "LOA30");
        assert_eq!(bands([0.0, 0.0, 0.0, 94.0, 6.0]).level(), "LOA10");
    }

    #[test]
    fn tolerance_boundary_is_in_tolerance() {
        // 30 mm above a face as 10 µm coordinates give it: 1.03 m − 1.0 m.
        let at = 103_000.0 * 1e-5 - 1.0;
        assert!(at > 0.030, "the rounding this slack exists for");
        assert_eq!(verdict(at, 0.030), Verdict::In);
        assert_eq!(verdict(-at, 0.030), Verdict::In);
        assert_eq!(verdict(0.03001, 0.030), Verdict::Over);
        assert_eq!(verdict(-0.03001, 0.030), Verdict::Under);
        assert!(compute(&[]).is_none());
    }

    #[test]
    fn histogram_range_follows_the_data_on_round_edges() {
        // 1000 points within ±3 mm and 2 mixed pixels 400 mm off: the range follows the 1000, not the two
        // nor the ±30 mm tolerance, and the two are counted beyond it.
        let mut d: Vec<f64> = (0..1000).map(|k| (k as f64 / 999.0 - 0.5) * 0.006).collect();
        d.extend([-0.4, 0.4]);
        let h = histogram(&mut d, 0.030, 40);
        assert!(close(h.lo_mm, -4.0) && close(h.hi_mm, 4.0) && close(h.bin_mm, 0.2), "{h:?}");
        assert_eq!((h.counts.iter().sum::<u64>(), h.below, h.above), (1000, 1, 1));
        // The range holds 0 even when every point is off to one side, and an empty histogram spans ±2 tol.
        let h = histogram(&mut [0.040, 0.050, 0.060], 0.030, 4);
        assert!(h.lo_mm <= 0.0 && h.hi_mm >= 60.0 && h.above == 0, "{h:?}");
        let h = histogram(&mut [], 0.030, 4);
        assert!(h.lo_mm <= -60.0 && h.hi_mm >= 60.0 && h.counts == vec![0; 4], "{h:?}");
        assert_eq!([0.17, 0.2, 0.21, 0.3, 4.0].map(round_step), [0.2, 0.2, 0.25, 0.5, 5.0]);
    }
}
