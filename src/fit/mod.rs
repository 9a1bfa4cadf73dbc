//! Fitting of characteristic parameters per element kind (box girder cross-sections, rectangular pier
//! corners, footing circles, terrain TIN) into element definitions — the pivot of the pipeline.
//!
//! Every kind has a [`Fitter`]: one element's points in, [`ElementDef`]s out (a girder gives one definition
//! per segment). Fitters never assume anything about the bridge's position, orientation or size beyond the
//! element kind; they find axes, faces and extents from the points, and collect what they had to guess
//! (inferred vertices, dropped slices, low coverage) into [`FitQuality`](crate::element::FitQuality).
//! The kind of a file comes from its name ([`class_from_path`]), as a hand-segmented folder names them.

pub mod centreline;
pub(crate) mod column;
pub(crate) mod fillet;
pub mod footing;
pub mod girder;
pub(crate) mod hidden_face;
pub(crate) mod pad_footing;
pub mod pier;
pub(crate) mod section;
pub mod table;
pub mod terrain;
pub mod truth;
pub(crate) mod twin_piers;

use crate::cloud::PointCloud;
use crate::config::Fit;
use crate::element::{ElementClass, ElementDef, ElementSet, FaceSight, Geometry, World};
use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// One element's points in metres from a whole-metre origin: f64 differences stay exact to far below
/// the 10 µm quantum, while raw projected coordinates (6.6e6 m) would cost the fits digits.
#[derive(Debug, Clone)]
pub struct Points {
    /// World position of the local origin (whole metres), m.
    pub origin: [f64; 3],
    /// The points relative to [`origin`](Self::origin), world axes, m.
    pub xyz: Vec<[f64; 3]>,
}

impl Points {
    /// The cloud's points in the cloud's own frame (its origin is already on whole metres).
    pub fn from_cloud(cloud: &PointCloud) -> Points {
        Points { origin: cloud.frame().origin(), xyz: (0..cloud.len()).map(|i| cloud.local(i)).collect() }
    }

    /// Points from world coordinates (tests, generated data): the origin is the first point, rounded.
    pub fn from_world(world: &[[f64; 3]]) -> Points {
        let origin = world.first().map(|p| p.map(f64::round)).unwrap_or([0.0; 3]);
        Points { origin, xyz: world.iter().map(|p| [p[0] - origin[0], p[1] - origin[1], p[2] - origin[2]]).collect() }
    }

    /// World coordinates of a point given in this set's local frame.
    pub fn world(&self, l: [f64; 3]) -> World {
        [self.origin[0] + l[0], self.origin[1] + l[1], self.origin[2] + l[2]]
    }
}

/// A fitter: points of one element in, element definitions out. `Err` is a reason (the caller names the
/// file); a fitter errs only when the points hold no element of its kind at all.
pub trait Fitter {
    /// Fits `points` as element number `index` of the fitter's kind (`pier_2` → 2; it becomes part of
    /// the definitions' ids).
    fn fit(&self, points: &Points, index: u32) -> std::result::Result<Vec<ElementDef>, String>;
}

/// The class of element a segmented file holds, from its name (case-insensitive prefix): girder/box,
/// pier, foundation/footing, terrain/ground. The fitter picks the kind within the class (a pier wall or
/// a column, a drum or a pad) from the points.
pub fn class_from_path(path: &Path) -> Option<ElementClass> {
    let name = path.file_name()?.to_string_lossy().to_lowercase();
    const PREFIXES: [(&str, ElementClass); 7] = [
        ("girder", ElementClass::Girder),
        ("box", ElementClass::Girder),
        ("pier", ElementClass::Pier),
        ("foundation", ElementClass::Foundation),
        ("footing", ElementClass::Foundation),
        ("terrain", ElementClass::Terrain),
        ("ground", ElementClass::Terrain),
    ];
    PREFIXES.iter().find(|(p, _)| name.starts_with(p)).map(|&(_, k)| k)
}

/// The fitter of a class. `around`: what a terrain meets (see [`terrain::Surroundings`]).
fn fitter<'a>(class: ElementClass, cfg: &'a Fit, around: &'a terrain::Surroundings) -> Box<dyn Fitter + 'a> {
    match class {
        ElementClass::Girder => Box::new(girder::GirderFitter { cfg: &cfg.girder }),
        ElementClass::Pier => Box::new(pier::PierFitter { cfg: &cfg.pier, prior_fillet: around.pier_fillet }),
        ElementClass::Foundation => Box::new(footing::FootingFitter { cfg: &cfg.foundation }),
        ElementClass::Terrain => Box::new(terrain::TerrainFitter { cfg: &cfg.terrain, around }),
        ElementClass::Other => Box::new(NoFitter),
    }
}

/// The "other" class (elements of a model another tool wrote, read for inspection) has nothing to fit.
struct NoFitter;

impl Fitter for NoFitter {
    fn fit(&self, _: &Points, _: u32) -> std::result::Result<Vec<ElementDef>, String> {
        Err("asbuilt fits girders, piers, foundations and terrain, no 'other' element".into())
    }
}

/// The element number in a file name (`pier_2.las` → 2), else `fallback`.
pub fn index_from_name(path: &Path, fallback: u32) -> u32 {
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let digits: String =
        stem.chars().rev().skip_while(|c| !c.is_ascii_digit()).take_while(|c| c.is_ascii_digit()).collect();
    digits.chars().rev().collect::<String>().parse().unwrap_or(fallback)
}

/// Fits one element's points; the error names the file. A terrain fitted this way covers its points'
/// extent only (see [`fit_points_in`]).
pub fn fit_points(
    class: ElementClass,
    points: &Points,
    index: u32,
    source: &Path,
    cfg: &Fit,
) -> Result<Vec<ElementDef>> {
    fit_points_among(class, points, index, source, cfg, &terrain::Surroundings::default())
}

/// [`fit_points`], a terrain covering `roi` as well (its outline beyond the ground extrapolated).
pub fn fit_points_in(
    class: ElementClass,
    points: &Points,
    index: u32,
    source: &Path,
    cfg: &Fit,
    roi: Option<terrain::Roi>,
) -> Result<Vec<ElementDef>> {
    fit_points_among(class, points, index, source, cfg, &terrain::Surroundings { roi, ..Default::default() })
}

/// [`fit_points`], a terrain meeting what is `around` it as well: covering its region of interest, and
/// at the height of each footing's bottom along its outline.
pub fn fit_points_among(
    class: ElementClass,
    points: &Points,
    index: u32,
    source: &Path,
    cfg: &Fit,
    around: &terrain::Surroundings,
) -> Result<Vec<ElementDef>> {
    let mut defs = fitter(class, cfg, around).fit(points, index).map_err(|r| Error::in_file(source, r))?;
    for d in &mut defs {
        d.provenance.sources = vec![source.to_path_buf()];
    }
    Ok(defs)
}

/// A file to fit and the kind of element it holds.
pub type Job = (ElementClass, PathBuf);

/// One element cloud to fit: its kind, its number within the kind, and the name of its source.
pub struct Item<'a> {
    /// The class of element the cloud holds.
    pub class: ElementClass,
    /// Element number within its kind ([`index_from_name`]).
    pub index: u32,
    /// Where the cloud came from (a file, or a name for clouds in memory), for provenance and errors.
    pub source: &'a Path,
    /// The element's points.
    pub cloud: &'a PointCloud,
}

/// Fits element clouds in parallel, one element per task; a list of definitions per item, in order.
/// Terrains are fitted last, to cover the region of interest around the girder fitted first
/// ([`terrain::Roi::around_girder`]).
fn fit_each(items: &[Item], cfg: &Fit) -> Result<Vec<Vec<ElementDef>>> {
    fit_each_with(items, cfg, OnFailure::Abort).map(|(out, _)| out)
}

/// What a failed element fit does to the whole fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OnFailure {
    /// Every failure is the fit's error (hand-segmented input: the user named the file).
    Abort,
    /// A pier or footing that cannot be fitted is left out with a warning (clouds an automatic
    /// segmentation cut: a fragment of clutter taken for a footing must not cost the whole model).
    LeaveOutPiersAndFootings,
}

/// [`fit_each`] under a failure policy; also returns the warnings of elements left out.
fn fit_each_with(items: &[Item], cfg: &Fit, on_failure: OnFailure) -> Result<(Vec<Vec<ElementDef>>, Vec<String>)> {
    use rayon::prelude::*;
    let fit = |it: &Item, around: &terrain::Surroundings| {
        fit_points_among(it.class, &Points::from_cloud(it.cloud), it.index, it.source, cfg, around)
    };
    let alone = terrain::Surroundings::default();
    let mut left_out = Vec::new();
    let tried: Vec<Option<Result<Vec<ElementDef>>>> =
        items.par_iter().map(|it| (it.class != ElementClass::Terrain).then(|| fit(it, &alone))).collect();
    let mut out: Vec<Option<Vec<ElementDef>>> = Vec::with_capacity(items.len());
    for (it, r) in items.iter().zip(tried) {
        let spare = matches!(it.class, ElementClass::Pier | ElementClass::Foundation)
            && on_failure == OnFailure::LeaveOutPiersAndFootings;
        out.push(match r {
            Some(Err(e)) if spare => {
                left_out.push(format!("{e}: left out of the model"));
                Some(Vec::new())
            }
            r => r.transpose()?,
        });
    }
    let around = terrain::Surroundings::of(&out.iter().flatten().flatten().cloned().collect::<Vec<_>>(), cfg);
    refit_unrounded_piers(items, &mut out, &around, cfg, &fit);
    let terrains: Vec<Vec<ElementDef>> = items
        .par_iter()
        .filter(|it| it.class == ElementClass::Terrain)
        .map(|it| fit(it, &around))
        .collect::<Result<_>>()?;
    let mut terrains = terrains.into_iter();
    for (slot, it) in out.iter_mut().zip(items) {
        if it.class == ElementClass::Terrain {
            *slot = terrains.next();
        }
    }
    Ok((out.into_iter().map(Option::unwrap_or_default).collect(), left_out))
}

/// Fits again, with the fillet radius the other piers showed ([`terrain::Surroundings::pier_fillet`]),
/// every rectangular pier whose own corners did not tell theirs and that uses the radius: its hidden
/// faces lie a fillet radius beyond where its side faces' straight points end, and where `[fit.pier]
/// fillets` asks for them its model corners are rounded. A re-fit that fails keeps the first.
fn refit_unrounded_piers(
    items: &[Item],
    out: &mut [Option<Vec<ElementDef>>],
    around: &terrain::Surroundings,
    cfg: &Fit,
    fit: &(impl Fn(&Item, &terrain::Surroundings) -> Result<Vec<ElementDef>> + Sync),
) {
    use rayon::prelude::*;
    if around.pier_fillet.is_none() {
        return;
    }
    let again: Vec<(usize, Vec<ElementDef>)> = items
        .par_iter()
        .zip(out.par_iter())
        .enumerate()
        .filter(|(_, (_, defs))| defs.iter().flatten().any(|e| wants_a_fillet(e, cfg.pier.fillets)))
        .filter_map(|(i, (it, _))| fit(it, around).ok().map(|d| (i, d)))
        .collect();
    for (i, defs) in again {
        out[i] = Some(defs);
    }
}

/// Whether `e` is a rectangular pier whose corners told no fillet radius though its fit uses one: to
/// place a hidden face, or (`fillets`) to round the model's corners.
fn wants_a_fillet(e: &ElementDef, fillets: bool) -> bool {
    let Geometry::Pier(p) = &e.geometry else { return false };
    p.told_fillet.is_none() && (fillets || p.faces.iter().any(|&f| f != FaceSight::Seen))
}

/// What each fitted element takes from the others: twin piers are thickened across their unseen faces
/// ([`twin_piers`]), footings taken down to the ground around them ([`footing::reach_ground`]), and pier
/// extents tied to the girder soffit and the footing or terrain they meet ([`pier::attach_extents`]).
fn meet_neighbours(elements: &mut [ElementDef]) {
    twin_piers::thicken_unseen_faces(elements);
    footing::reach_ground(elements);
    pier::attach_extents(elements);
}

/// Fits element clouds (in parallel, the result in the order of `items`), then lets them meet their
/// neighbours ([`meet_neighbours`]).
pub fn fit_clouds(items: &[Item], cfg: &Fit) -> Result<Vec<ElementDef>> {
    let mut elements: Vec<ElementDef> = fit_each(items, cfg)?.into_iter().flatten().collect();
    meet_neighbours(&mut elements);
    Ok(elements)
}

/// Fits named element clouds (`girder`, `pier_2`, `foundation` … — kind and number from the name, as in
/// a segmented folder, e.g. `asbuilt synth`'s in memory); names of no element kind are left out.
pub fn fit_named(clouds: &[(String, PointCloud)], cfg: &Fit) -> Result<Vec<ElementDef>> {
    let named: Vec<(ElementClass, PathBuf, &PointCloud)> = clouds
        .iter()
        .filter_map(|(name, cloud)| class_from_path(Path::new(name)).map(|k| (k, PathBuf::from(name), cloud)))
        .collect();
    let items: Vec<Item> = named
        .iter()
        .map(|(kind, source, cloud)| Item { class: *kind, index: index_from_name(source, 1), source, cloud })
        .collect();
    fit_clouds(&items, cfg)
}

/// Fits a list of (kind, file) pairs into an element set, ordered by kind and file name: XLSX files are
/// read as characteristic values, point clouds fitted in parallel; pier extents are then tied to the
/// girder soffit and the footing or terrain they meet.
pub fn fit_files(
    files: &[(ElementClass, PathBuf)],
    read: &crate::cloud::io::ReadOptions,
    cfg: &Fit,
    bridge: &str,
    epsg: u32,
) -> Result<ElementSet> {
    fit_files_with(files, read, cfg, (bridge, epsg), OnFailure::Abort).map(|(set, _)| set)
}

/// [`fit_files`] under a failure policy; also returns the warnings of elements left out.
pub fn fit_files_with(
    files: &[(ElementClass, PathBuf)],
    read: &crate::cloud::io::ReadOptions,
    cfg: &Fit,
    (bridge, epsg): (&str, u32),
    on_failure: OnFailure,
) -> Result<(ElementSet, Vec<String>)> {
    let mut counters = std::collections::BTreeMap::new();
    let mut ordered: Vec<&(ElementClass, PathBuf)> = files.iter().collect();
    ordered.sort();
    // Per file: the element read from a table, or the position of its cloud among those to fit.
    let (mut slots, mut clouds) = (Vec::new(), Vec::new());
    for (kind, path) in ordered {
        let n = counters.entry(*kind).or_insert(0u32);
        *n += 1;
        let index = index_from_name(path, *n);
        if is_xlsx(path) {
            slots.push(Err(table::read_xlsx(path, index)?));
        } else {
            slots.push(Ok(clouds.len()));
            clouds.push((*kind, index, path, crate::cloud::io::read(path, read)?));
        }
    }
    let items: Vec<Item> =
        clouds.iter().map(|(kind, index, source, cloud)| Item { class: *kind, index: *index, source, cloud }).collect();
    let (fitted, left_out) = fit_each_with(&items, cfg, on_failure)?;
    let mut fitted: Vec<Option<Vec<ElementDef>>> = fitted.into_iter().map(Some).collect();
    let mut elements = Vec::new();
    for slot in slots {
        match slot {
            Ok(k) => elements.extend(fitted[k].take().unwrap_or_default()),
            Err(table) => elements.push(table),
        }
    }
    meet_neighbours(&mut elements);
    let set = ElementSet::new(bridge, epsg, elements);
    set.validate().map_err(|(k, r)| Error::Usage(format!("fitted elements are inconsistent at {k}: {r}")))?;
    Ok((set, left_out))
}

/// Every point-cloud file of a segmented folder whose name gives its kind, sorted by name; files with
/// other names are returned separately so the caller can say they were skipped.
pub fn scan_folder(dir: &Path) -> Result<(Vec<Job>, Vec<PathBuf>)> {
    let rd = std::fs::read_dir(dir).map_err(|e| Error::io(dir, "read folder", e))?;
    let mut paths: Vec<PathBuf> = rd.filter_map(|e| e.ok().map(|e| e.path())).collect();
    paths.sort();
    let (mut known, mut other) = (Vec::new(), Vec::new());
    for p in paths {
        let is_cloud = crate::cloud::io::Format::from_path(&p).is_ok() || is_xlsx(&p);
        match class_from_path(&p) {
            // A folder named like an element cloud (`girder.ply/`) is kept, so that reading it fails
            // loudly instead of the bridge being built without that element.
            Some(k) if is_cloud => known.push((k, p)),
            _ if !p.is_file() => {}
            _ => other.push(p),
        }
    }
    Ok((known, other))
}

/// Characteristic values in the reference XLSX layout rather than points.
pub fn is_xlsx(path: &Path) -> bool {
    path.extension().is_some_and(|e| e.eq_ignore_ascii_case("xlsx"))
}

/// Builds a JSON parameter map for provenance.
fn params(value: impl serde::Serialize) -> serde_json::Map<String, serde_json::Value> {
    match serde_json::to_value(value) {
        Ok(serde_json::Value::Object(m)) => m,
        _ => serde_json::Map::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kind_and_index_come_from_the_file_name() {
        assert_eq!(class_from_path(Path::new("seg/Girder_all.las")), Some(ElementClass::Girder));
        assert_eq!(class_from_path(Path::new("BOX.xyz")), Some(ElementClass::Girder));
        assert_eq!(class_from_path(Path::new("Foundation.e57")), Some(ElementClass::Foundation));
        assert_eq!(class_from_path(Path::new("ground-points.ply")), Some(ElementClass::Terrain));
        assert_eq!(class_from_path(Path::new("railing.las")), None);
        assert_eq!(index_from_name(Path::new("pier_12.las"), 1), 12);
        assert_eq!(index_from_name(Path::new("pier3b.las"), 1), 3);
        assert_eq!(index_from_name(Path::new("pier.las"), 4), 4);
    }
}
