//! What the output files carry besides the model: the concrete class, the elements file the model came
//! from, the inspection's deviations, and the time the file says it was written. Every model format takes
//! the same [`ExportOptions`], so the property sets in glTF and USD are the IFC file's.

use std::collections::BTreeMap;

/// What goes into the files besides the model.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportOptions {
    /// FILE_NAME time stamp of the IFC header (ISO 8601); fixed by the caller so the same input gives the
    /// same bytes. glTF and USD write no time.
    pub time_stamp: String,
    /// Concrete strength class for Pset_ConcreteElementGeneral; `None` when not known.
    pub concrete_class: Option<String>,
    /// The elements file the model came from (project provenance).
    pub source: String,
    /// Deviation results by element id, written as 'Asbuilt_Deviation' (empty until inspected).
    pub deviations: BTreeMap<String, Deviation>,
}

impl ExportOptions {
    /// What a configuration asks the file to carry besides the model, for the model read from `source`:
    /// every command that writes IFC (`run`, `export`) builds its options here. `stamp_time` writes the
    /// current time (else `SOURCE_DATE_EPOCH` or the epoch, so the same input gives the same bytes); the
    /// deviations are empty until an inspection fills them.
    pub fn from_config(cfg: &crate::config::Config, source: impl Into<String>, stamp_time: bool) -> ExportOptions {
        ExportOptions {
            time_stamp: time_stamp(stamp_time),
            concrete_class: Some(cfg.project.concrete_class.clone()).filter(|c| !c.is_empty()),
            source: source.into(),
            deviations: BTreeMap::new(),
        }
    }
}

/// One element's deviation of the scan from the model (`asbuilt inspect`), in metres and ratios.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Deviation {
    /// Name of the tolerance class ("NPRA R762 class B").
    pub tolerance_class: String,
    /// ± tolerance, m.
    pub tolerance: f64,
    /// Points compared.
    pub points: u64,
    /// Mean signed deviation, m (positive: the scan lies outside the model surface).
    pub mean: f64,
    /// Root mean square of the deviations, m.
    pub rms: f64,
    /// Standard deviation of the deviations, m.
    pub std_dev: f64,
    /// Smallest (most negative) deviation, m.
    pub min: f64,
    /// Largest deviation, m.
    pub max: f64,
    /// Share of the compared points within the tolerance (0–1).
    pub in_tolerance: f64,
    /// Share of the compared points above the tolerance (0–1).
    pub over_tolerance: f64,
    /// Share of the compared points below the tolerance (0–1).
    pub under_tolerance: f64,
}

/// ISO 8601 UTC date and time of a Unix time (civil-from-days, proleptic Gregorian).
pub fn iso8601(secs: i64) -> String {
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}", rem / 3600, rem % 3600 / 60, rem % 60)
}

/// The header time: SOURCE_DATE_EPOCH when set (reproducible builds), now with `--stamp-time`, else the
/// Unix epoch — outputs carry no time unless asked, so the same input always gives the same bytes.
pub fn time_stamp(now: bool) -> String {
    let secs = match std::env::var("SOURCE_DATE_EPOCH").ok().and_then(|s| s.trim().parse::<i64>().ok()) {
        Some(secs) => secs,
        None if now => {
            std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs() as i64)
        }
        None => 0,
    };
    iso8601(secs)
}
