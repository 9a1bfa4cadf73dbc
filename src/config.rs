//! Project configuration: `asbuilt.toml`.
//!
//! Every option has a default (the values of [`Config::default`], which `templates/asbuilt.toml` spells out
//! with comments and a test keeps equal), so an empty file — or none — is a valid project. Unknown keys are
//! errors that name the key, the file and the line, because a misspelt option silently ignored is a model
//! built with the wrong parameters. Command-line flags override the file through [`Overrides`]
//! (`--set fit.girder.slice_spacing=0.25`). The JSON schema in `schemas/asbuilt.config.schema.json` is
//! generated from these types (`asbuilt schema config`) and checked by a test.
//!
//! # Ranges
//! Values are range-checked when the file is loaded, before any work starts: a zero or `nan` slice
//! spacing used to loop forever, `1e-9` to ask for 960 GB, a negative tolerance to report 0 % within it,
//! and a `nan` to fail at export after six files were written. The ranges live in the schema
//! (`#[schemars(range(...))]`, shown by `asbuilt schema config`) and [`validate`] checks a configuration
//! against that same schema, so the documentation and the check cannot disagree. Every number must be
//! finite. The limits follow from the data, not from a case:
//! - lengths that step through space (slice spacings and widths, segment lengths, contour interval): at
//!   least 1 mm, below the scanner's 1.2 mm range noise, so a finer step adds work and memory, not data;
//! - plan-grid cells and voxels: at least 1 cm, a cell must be able to hold scan points (terrestrial scans
//!   of a bridge site are several millimetres apart at best), and the cell count grows with 1/cell²;
//! - tolerances: at least 0.01 mm, the cloud's 10 µm quantum (nothing finer can be measured);
//! - distances, margins and thresholds: not negative (0 switches the `clean` steps off).

use crate::error::{Error, Location, Result};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The whole `asbuilt.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// `[project]`: name, coordinate reference system, material.
    pub project: Project,
    /// `[input]`: the scan files and how to read them.
    pub input: Input,
    /// `[tolerances]`: acceptance bands for `inspect`.
    pub tolerances: Tolerances,
    /// `[findings]`: the smallest deviation regions `inspect` reports as findings.
    pub findings: Findings,
    /// `[fit]`: fitting options per element kind.
    pub fit: Fit,
    /// `[segment]`: automatic segmentation of a merged scan.
    pub segment: Segment,
    /// `[output]`: where and in which formats the model is written.
    pub output: Output,
    /// `[clean]`: outlier filters and downsampling of `asbuilt clean`.
    pub clean: Clean,
}

/// What the bridge is and where it stands.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct Project {
    /// Bridge name, used for the IFC project/site and report titles.
    pub name: String,
    /// EPSG code of the projected coordinate reference system of the scans (e.g. 25832 for ETRS89 / UTM 32N);
    /// 0 when unknown (no georeferencing is written).
    pub epsg: u32,
    /// Concrete strength class written to the material properties (EN 206 notation).
    pub concrete_class: String,
}

impl Default for Project {
    fn default() -> Self {
        Project { name: "Bridge".into(), epsg: 0, concrete_class: "C35/45".into() }
    }
}

/// Which scan files to read.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Input {
    /// Scan files (station scans or one merged cloud), relative to the configuration file.
    pub files: Vec<PathBuf>,
    /// Forces a point-cloud format instead of the file extension (xyz, pts, ptx, ply, las, laz, e57).
    pub format: Option<crate::cloud::io::Format>,
    /// Column meaning of ASCII files, e.g. "x y z intensity r g b"; unset: from the header line, else x y z.
    pub columns: Option<String>,
}

/// Acceptance tolerances per element class, in millimetres (± around the model surface).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct Tolerances {
    /// Name of the tolerance class, written into reports.
    pub class: String,
    /// Girder segments, mm.
    #[schemars(range(min = 0.01))]
    pub girder_mm: f64,
    /// Piers and columns, mm.
    #[schemars(range(min = 0.01))]
    pub pier_mm: f64,
    /// Drum and pad footings, mm.
    #[schemars(range(min = 0.01))]
    pub foundation_mm: f64,
    /// Terrain surface, mm.
    #[schemars(range(min = 0.01))]
    pub terrain_mm: f64,
    /// Any other element of a model another tool wrote (railings, bearings, proxies), mm.
    #[schemars(range(min = 0.01))]
    pub other_mm: f64,
}

impl Default for Tolerances {
    /// NPRA R762 chapter 84, tolerance class B.
    fn default() -> Self {
        Tolerances {
            class: "NPRA R762 class B".into(),
            girder_mm: 30.0,
            pier_mm: 30.0,
            foundation_mm: 100.0,
            terrain_mm: 100.0,
            other_mm: 30.0,
        }
    }
}

/// What makes a region of deviations a finding (`asbuilt inspect`): a surface region, not a speck.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct Findings {
    /// Smallest finding on girder segments.
    pub girder: FindingRule,
    /// Smallest finding on piers and columns.
    pub pier: FindingRule,
    /// Smallest finding on drum and pad footings.
    pub foundation: FindingRule,
    /// Smallest finding on the terrain.
    pub terrain: FindingRule,
    /// Smallest finding on any other element of a model another tool wrote.
    pub other: FindingRule,
    /// Fewest scan points per m² of a finding's surface: sparser regions are too thinly sampled to tell
    /// a defect from noise.
    pub min_density_per_m2: f64,
    /// Shortest stretch of a deck edge without railing returns, where the edge itself was seen, that is a
    /// missing railing, m (posts are 1.5–2.5 m apart, but the rails between them return all along).
    pub railing_min_gap_m: f64,
}

/// The smallest defect worth a finding on one element class.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FindingRule {
    /// Smallest area of a finding, m².
    pub min_area_m2: f64,
    /// Smallest depth (recess) or height (bulge) of a finding, mm.
    pub min_depth_mm: f64,
}

impl Default for Findings {
    /// Concrete: spalling of 0.1 m² and 20 mm is what a bridge inspection records (a hand-sized spall
    /// exposes no reinforcement). Terrain: nothing smaller than its tolerance over a few square metres.
    fn default() -> Self {
        let concrete = FindingRule { min_area_m2: 0.1, min_depth_mm: 20.0 };
        Findings {
            girder: concrete.clone(),
            pier: concrete.clone(),
            foundation: concrete.clone(),
            other: concrete,
            terrain: FindingRule { min_area_m2: 2.0, min_depth_mm: 100.0 },
            min_density_per_m2: 100.0,
            railing_min_gap_m: 1.0,
        }
    }
}

impl Findings {
    /// Refuses rules that cannot select anything, naming the key.
    pub fn check(&self) -> std::result::Result<(), String> {
        let rules = [
            ("girder", &self.girder),
            ("pier", &self.pier),
            ("foundation", &self.foundation),
            ("terrain", &self.terrain),
            ("other", &self.other),
        ];
        for (name, r) in rules {
            if !(r.min_area_m2.is_finite() && r.min_area_m2 > 0.0 && r.min_depth_mm.is_finite() && r.min_depth_mm > 0.0)
            {
                return Err(format!("findings.{name}: min_area_m2 and min_depth_mm must be positive numbers"));
            }
        }
        if !(self.min_density_per_m2.is_finite() && self.min_density_per_m2 >= 0.0) {
            return Err("findings.min_density_per_m2 must be a number ≥ 0".into());
        }
        if !(self.railing_min_gap_m.is_finite() && self.railing_min_gap_m > 0.0) {
            return Err("findings.railing_min_gap_m must be a number > 0".into());
        }
        Ok(())
    }
}

/// Fitting options per element kind.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Fit {
    /// `[fit.girder]`: cross-section slices and segmentation of the girder.
    pub girder: GirderFit,
    /// `[fit.pier]`: slices of piers and columns.
    pub pier: PierFit,
    /// `[fit.foundation]`: circle slices of drum footings.
    pub foundation: FoundationFit,
    /// `[fit.terrain]`: the terrain TIN and its contours.
    pub terrain: TerrainFit,
}

/// How the girder is sliced into cross-sections and cut into segments of piecewise-linear depth.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct GirderFit {
    /// Distance between cross-section slices along the axis, m.
    #[schemars(range(min = 0.001))]
    pub slice_spacing: f64,
    /// Half thickness of the slab of points that makes one slice, m.
    #[schemars(range(min = 0.001))]
    pub slice_half_width: f64,
    /// Shortest girder segment, m.
    #[schemars(range(min = 0.001))]
    pub min_segment_length: f64,
    /// Longest girder segment, m.
    #[schemars(range(min = 0.001))]
    pub max_segment_length: f64,
    /// Fit corner fillet radii.
    pub fillets: bool,
    /// How far from each corner points are left out of the face fits (fillets, mixed pixels), m; at most
    /// 30 % of a face's length is left out at each end.
    #[schemars(range(min = 0.0))]
    pub corner_exclusion: f64,
    /// A segment ends where its inner sections leave the straight interpolation between its end sections
    /// by more than this, m (so segments are shorter where the depth changes fastest).
    #[schemars(range(min = 0.0))]
    pub segment_tolerance: f64,
}

impl Default for GirderFit {
    fn default() -> Self {
        GirderFit {
            slice_spacing: 0.5,
            slice_half_width: 0.05,
            min_segment_length: 3.0,
            max_segment_length: 16.5,
            fillets: false,
            corner_exclusion: 0.15,
            segment_tolerance: 0.01,
        }
    }
}

/// How piers and columns are sliced along their axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct PierFit {
    /// Distance between slices along the pier axis, m.
    #[schemars(range(min = 0.001))]
    pub slice_spacing: f64,
    /// Half thickness of one slice, m.
    #[schemars(range(min = 0.001))]
    pub slice_half_width: f64,
    /// Fit a corner fillet radius per corner (from the points near the corners seen whole).
    pub fillets: bool,
}

impl Default for PierFit {
    fn default() -> Self {
        PierFit { slice_spacing: 0.25, slice_half_width: 0.05, fillets: false }
    }
}

/// How drum footings are sliced into horizontal circles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct FoundationFit {
    /// Distance between horizontal circle slices, m.
    #[schemars(range(min = 0.001))]
    pub slice_spacing: f64,
    /// Radius variation below which the footing is modelled as one exact cylinder, m.
    #[schemars(range(min = 0.0))]
    pub cylinder_tolerance: f64,
}

impl Default for FoundationFit {
    fn default() -> Self {
        FoundationFit { slice_spacing: 0.5, cylinder_tolerance: 0.01 }
    }
}

/// How the terrain TIN is built from the ground points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct TerrainFit {
    /// Grid cell of the terrain TIN, m.
    #[schemars(range(min = 0.01))]
    pub cell: f64,
    /// Contour line interval, m.
    #[schemars(range(min = 0.001))]
    pub contour_interval: f64,
    /// Largest vertical distance of a ground point from the decimated TIN, m.
    #[schemars(range(min = 0.0))]
    pub max_error: f64,
}

impl Default for TerrainFit {
    fn default() -> Self {
        TerrainFit { cell: 1.0, contour_interval: 1.0, max_error: 0.02 }
    }
}

/// Automatic segmentation of a merged scan into element clouds (`asbuilt segment`); see `segment` module docs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct Segment {
    /// Cell of the plan grid on which ground, girder footprint, soffit and deck top are rastered, m.
    #[schemars(range(min = 0.01))]
    pub cell: f64,
    /// Steepest terrain slope the ground filter keeps (rise per run).
    #[schemars(range(min = 0.0))]
    pub ground_max_slope: f64,
    /// Widest object without ground returns below it (the girder where the terrain is occluded), m.
    #[schemars(range(min = 0.001))]
    pub ground_max_window: f64,
    /// Points up to this height above the ground surface are terrain, m.
    #[schemars(range(min = 0.0))]
    pub ground_tolerance: f64,
    /// Voxel edge of the isolated-point test, m.
    #[schemars(range(min = 0.01))]
    pub noise_voxel: f64,
    /// A point whose voxel and its 26 neighbours hold fewer points than this is an isolated outlier.
    pub noise_min_neighbours: u32,
    /// Height of the slices in which piers are followed from mid-height up and down, m.
    #[schemars(range(min = 0.001))]
    pub slice: f64,
    /// How far outside a pier's outline in the previous slice its points may lie, m.
    #[schemars(range(min = 0.0))]
    pub pier_margin: f64,
    /// Points this far below the girder's underside (soffit) still belong to the girder, m.
    #[schemars(range(min = 0.0))]
    pub surface_tolerance: f64,
    /// Points more than this above the deck top surface are deck furniture (railings, lamp posts), m.
    #[schemars(range(min = 0.0))]
    pub deck_clutter_height: f64,
    /// Fewest points of a pier cloud.
    pub min_pier_points: usize,
}

impl Default for Segment {
    fn default() -> Self {
        Segment {
            cell: 0.5,
            ground_max_slope: 0.3,
            ground_max_window: 40.0,
            ground_tolerance: 0.15,
            noise_voxel: 0.25,
            noise_min_neighbours: 4,
            slice: 0.25,
            pier_margin: 0.15,
            surface_tolerance: 0.05,
            deck_clutter_height: 0.08,
            min_pier_points: 200,
        }
    }
}

/// `asbuilt clean`: outlier filters and downsampling (a zero switches a step off).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct Clean {
    /// Statistical outlier removal: neighbours per point (0 = off).
    pub sor_k: usize,
    /// Statistical outlier removal: points whose mean neighbour distance exceeds mean + this × std go.
    #[schemars(range(min = 0.0))]
    pub sor_sigma: f64,
    /// Radius outlier removal: search radius, m (0 = off).
    #[schemars(range(min = 0.0))]
    pub radius: f64,
    /// Radius outlier removal: fewest other points within the radius to stay.
    pub radius_min_neighbours: usize,
    /// Small-cluster removal: points closer than this are connected, m (0 = off).
    #[schemars(range(min = 0.0))]
    pub cluster_radius: f64,
    /// Small-cluster removal: connected components with fewer points go.
    pub cluster_min_points: usize,
    /// Voxel downsampling: voxel size, m (0 = off).
    #[schemars(range(min = 0.0))]
    pub voxel: f64,
}

impl Default for Clean {
    fn default() -> Self {
        Clean {
            sor_k: 16,
            sor_sigma: 3.0,
            radius: 0.0,
            radius_min_neighbours: 4,
            cluster_radius: 0.1,
            cluster_min_points: 50,
            voxel: 0.0,
        }
    }
}

/// An output format of the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum OutputFormat {
    /// IFC4 model, `bridge.ifc`.
    Ifc4,
    /// IFC 4.3 model, `bridge_ifc4x3.ifc`.
    Ifc4x3,
    /// glTF as JSON with the buffer embedded, `bridge.gltf`.
    Gltf,
    /// Binary glTF, `bridge.glb`.
    Glb,
    /// USD in ASCII form, `bridge.usda`.
    Usd,
    /// Characteristic values workbook, `characteristic_values.xlsx` (written by the fit stage).
    Xlsx,
    /// Characteristic values table, `characteristic_values.csv` (written by the fit stage).
    Csv,
    /// `elements.json`, which every run writes anyway.
    Json,
}

/// Where the model goes and in which formats.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct Output {
    /// Output folder, relative to the configuration file.
    pub dir: PathBuf,
    /// Model formats to write.
    pub formats: Vec<OutputFormat>,
    /// Scan points in the glTF deviation layer (evenly spaced compared points; 0 = no layer).
    pub deviation_points: usize,
}

impl Default for Output {
    fn default() -> Self {
        Output {
            dir: PathBuf::from("out"),
            formats: vec![OutputFormat::Ifc4, OutputFormat::Glb, OutputFormat::Xlsx],
            deviation_points: 200_000,
        }
    }
}

/// `key=value` pairs from the command line that override the file (`--set`); the value is TOML
/// (`0.25`, `true`, `"C40/50"`, `["ifc4", "glb"]`), a bare word is taken as a string.
#[derive(Debug, Clone, Default)]
pub struct Overrides(pub Vec<(String, String)>);

impl Overrides {
    /// Parses `key=value` strings.
    pub fn parse(items: &[String]) -> Result<Overrides> {
        items
            .iter()
            .map(|s| match s.split_once('=') {
                Some((k, v)) if !k.trim().is_empty() => Ok((k.trim().to_string(), v.trim().to_string())),
                _ => Err(Error::Usage(format!("--set expects key=value, got `{s}`"))),
            })
            .collect::<Result<Vec<_>>>()
            .map(Overrides)
    }

    fn apply(&self, doc: &mut toml::Table) -> Result<()> {
        for (key, raw) in &self.0 {
            let value = parse_value(raw);
            let mut table = &mut *doc;
            let (parents, last) = key.rsplit_once('.').map_or((None, key.as_str()), |(p, l)| (Some(p), l));
            for p in parents.into_iter().flat_map(|p| p.split('.')) {
                let entry = table.entry(p.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
                table =
                    entry.as_table_mut().ok_or_else(|| Error::Usage(format!("--set {key}: `{p}` is not a section")))?;
            }
            table.insert(last.to_string(), value);
        }
        Ok(())
    }
}

fn parse_value(raw: &str) -> toml::Value {
    let doc = format!("v = {raw}");
    match doc.parse::<toml::Table>() {
        Ok(mut t) => t.remove("v").unwrap_or_else(|| toml::Value::String(raw.to_string())),
        Err(_) => toml::Value::String(raw.to_string()),
    }
}

/// The configuration file looked for when none is named.
pub const DEFAULT_FILE: &str = "asbuilt.toml";

/// A loaded configuration and where it came from (relative paths in it are relative to that folder).
#[derive(Debug, Clone)]
pub struct Loaded {
    /// The configuration, overrides applied and ranges checked.
    pub config: Config,
    /// The file it was read from; `None` when no file was named and `./asbuilt.toml` does not exist
    /// (the defaults; relative paths are then relative to the working folder).
    pub source: Option<PathBuf>,
}

impl Loaded {
    /// Resolves a path from the configuration against the configuration file's folder.
    pub fn resolve(&self, p: &Path) -> PathBuf {
        match self.source.as_deref().and_then(Path::parent) {
            Some(dir) if p.is_relative() => dir.join(p),
            _ => p.to_path_buf(),
        }
    }
}

/// Loads `path`, or `./asbuilt.toml` when it exists, or the defaults; then applies the overrides.
pub fn load(path: Option<&Path>, overrides: &Overrides) -> Result<Loaded> {
    let source = match path {
        Some(p) => Some(p.to_path_buf()),
        None => Some(PathBuf::from(DEFAULT_FILE)).filter(|p| p.exists()),
    };
    let text = match &source {
        Some(p) => std::fs::read_to_string(p).map_err(|e| Error::io(p, "read", e))?,
        None => String::new(),
    };
    let shown = source.clone().unwrap_or_else(|| PathBuf::from("(defaults)"));
    let config = parse(&shown, &text, overrides)?;
    Ok(Loaded { config, source })
}

/// Parses configuration text; errors name `path`, the line and the offending key.
pub fn parse(path: &Path, text: &str, overrides: &Overrides) -> Result<Config> {
    let config = deserialize(path, text, overrides)?;
    validate(&config).map_err(|(key, reason)| match find_key_line(text, &key) {
        Some(l) => Error::at_line(path, l, format!("{reason} (key `{key}`)")),
        None => Error::input(path, Location::Key(key), reason),
    })?;
    Ok(config)
}

/// Checks every number of `config` against the ranges of its schema (see the module docs); on failure
/// the dotted key and the reason.
pub fn validate(config: &Config) -> std::result::Result<(), (String, String)> {
    let schema = schema();
    let value =
        serde_json::to_value(config).map_err(|e| (String::new(), format!("cannot check the configuration: {e}")))?;
    check_node(&schema, &schema, &value, "")?;
    let g = &config.fit.girder;
    if g.max_segment_length < g.min_segment_length {
        return Err((
            "fit.girder.max_segment_length".into(),
            format!("{} is less than min_segment_length {}", g.max_segment_length, g.min_segment_length),
        ));
    }
    Ok(())
}

/// Walks one schema node and its value: objects by property, numbers against `minimum` / `maximum`.
/// Non-finite numbers serialise to JSON `null`, which a number-typed node does not accept.
fn check_node(
    root: &serde_json::Value,
    node: &serde_json::Value,
    value: &serde_json::Value,
    key: &str,
) -> std::result::Result<(), (String, String)> {
    use serde_json::Value;
    let node = match node.get("$ref").and_then(Value::as_str).and_then(|r| r.strip_prefix("#/")) {
        Some(pointer) => root.pointer(&format!("/{pointer}")).unwrap_or(node),
        None => node,
    };
    if let (Some(props), Value::Object(map)) = (node.get("properties").and_then(Value::as_object), value) {
        for (name, sub) in props {
            if let Some(v) = map.get(name) {
                let dotted = if key.is_empty() { name.clone() } else { format!("{key}.{name}") };
                check_node(root, sub, v, &dotted)?;
            }
        }
        return Ok(());
    }
    let types: Vec<&str> = match node.get("type") {
        Some(Value::String(t)) => vec![t.as_str()],
        Some(Value::Array(ts)) => ts.iter().filter_map(Value::as_str).collect(),
        _ => Vec::new(),
    };
    let numeric = types.iter().any(|t| *t == "number" || *t == "integer");
    if !numeric {
        return Ok(());
    }
    match value {
        Value::Null if !types.contains(&"null") => {
            Err((key.to_string(), "must be a finite number, not nan or infinity".into()))
        }
        Value::Number(n) => {
            let v = n.as_f64().unwrap_or(f64::NAN);
            if let Some(min) = node.get("minimum").and_then(Value::as_f64)
                && !(v >= min)
            {
                return Err((key.to_string(), format!("{v} is below the smallest allowed value {min}")));
            }
            if let Some(max) = node.get("maximum").and_then(Value::as_f64)
                && !(v <= max)
            {
                return Err((key.to_string(), format!("{v} is above the largest allowed value {max}")));
            }
            Ok(())
        }
        _ => Ok(()),
    }
}

/// Parses configuration text into the types, without range checks.
fn deserialize(path: &Path, text: &str, overrides: &Overrides) -> Result<Config> {
    let mut doc: toml::Table = text.parse().map_err(|e: toml::de::Error| toml_error(path, text, &e))?;
    overrides.apply(&mut doc)?;
    let value = toml::Value::Table(doc);
    serde_path_to_error::deserialize::<_, Config>(value).map_err(|e| {
        let key = e.path().to_string();
        let line = find_key_line(text, &key);
        let reason = format!("{} (key `{key}`)", e.inner().message());
        match line {
            Some(l) => Error::at_line(path, l, reason),
            None => Error::input(path, Location::Key(key), e.inner().message().to_string()),
        }
    })
}

fn toml_error(path: &Path, text: &str, e: &toml::de::Error) -> Error {
    match e.span() {
        Some(span) => {
            let line = text[..span.start.min(text.len())].matches('\n').count() as u64 + 1;
            Error::at_line(path, line, e.message().to_string())
        }
        None => Error::in_file(path, e.message().to_string()),
    }
}

/// The line on which a dotted key is set: its section header, then the key inside it.
fn find_key_line(text: &str, dotted: &str) -> Option<u64> {
    let parts: Vec<&str> = dotted.split('.').collect();
    let (last, sections) = parts.split_last()?;
    let want = sections.join(".");
    let mut current = String::new();
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        if let Some(h) = t.strip_prefix('[').and_then(|s| s.strip_suffix(']')) {
            current = h.trim().to_string();
            if current == dotted || current.starts_with(&format!("{dotted}.")) {
                return Some(i as u64 + 1);
            }
            continue;
        }
        let key = t.split('=').next().unwrap_or("").trim();
        let (prefix, leaf) = match key.rsplit_once('.') {
            Some((p, l)) => (if current.is_empty() { p.to_string() } else { format!("{current}.{p}") }, l),
            None => (current.clone(), key),
        };
        if leaf == *last && prefix == want {
            return Some(i as u64 + 1);
        }
    }
    None
}

/// The commented template `asbuilt init` writes.
pub const TEMPLATE: &str = include_str!("../templates/asbuilt.toml");

/// The JSON schema of the configuration.
pub fn schema() -> serde_json::Value {
    schemars::schema_for!(Config).to_value()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(text: &str) -> Result<Config> {
        parse(Path::new("asbuilt.toml"), text, &Overrides::default())
    }

    #[test]
    fn template_spells_out_the_defaults() {
        assert_eq!(p(TEMPLATE).unwrap(), Config::default());
    }

    #[test]
    fn empty_file_is_all_defaults() {
        assert_eq!(p("").unwrap(), Config::default());
    }

    #[test]
    fn unknown_keys_name_key_file_and_line() {
        let e = p("[project]\nname = \"A\"\n\n[fit.girder]\nslice_spacng = 0.5\n").unwrap_err().to_string();
        assert!(e.starts_with("asbuilt.toml:5: unknown field `slice_spacng`"), "{e}");
        assert!(e.ends_with("(key `fit.girder.slice_spacng`)"), "{e}");
        let e = p("[projet]\nname = 1\n").unwrap_err().to_string();
        assert!(e.starts_with("asbuilt.toml:1: unknown field `projet`"), "{e}");
    }

    #[test]
    fn wrong_types_and_syntax_are_located() {
        let e = p("[tolerances]\ngirder_mm = \"thirty\"\n").unwrap_err().to_string();
        assert!(e.starts_with("asbuilt.toml:2: invalid type: string \"thirty\", expected f64"), "{e}");
        let e = p("[output]\nformats = [\"ifc4\",\n").unwrap_err().to_string();
        assert!(e.starts_with("asbuilt.toml:"), "{e}");
    }

    #[test]
    fn out_of_range_values_name_key_and_line() {
        let e = p("[fit.girder]\nslice_spacing = 0\n").unwrap_err().to_string();
        assert_eq!(e, "asbuilt.toml:2: 0 is below the smallest allowed value 0.001 (key `fit.girder.slice_spacing`)");
        let e = p("[fit]\npier.slice_spacing = nan\n").unwrap_err().to_string();
        assert_eq!(e, "asbuilt.toml:2: must be a finite number, not nan or infinity (key `fit.pier.slice_spacing`)");
        let e = p("[tolerances]\ngirder_mm = -30\n").unwrap_err().to_string();
        assert!(e.starts_with("asbuilt.toml:2: -30 is below"), "{e}");
        let o = Overrides::parse(&["clean.voxel=-1".into()]).unwrap();
        let e = parse(Path::new("a.toml"), "", &o).unwrap_err().to_string();
        assert_eq!(e, "a.toml: key `clean.voxel`: -1 is below the smallest allowed value 0");
        // Zero still switches a clean step off, and every default is in range.
        assert!(p("[clean]\nvoxel = 0\nradius = 0\n").is_ok());
        assert_eq!(validate(&Config::default()), Ok(()));
    }

    #[test]
    fn the_schema_carries_the_ranges() {
        let s = schema();
        assert_eq!(s["$defs"]["GirderFit"]["properties"]["slice_spacing"]["minimum"], 0.001);
        assert_eq!(s["$defs"]["Tolerances"]["properties"]["girder_mm"]["minimum"], 0.01);
        assert_eq!(s["$defs"]["TerrainFit"]["properties"]["cell"]["minimum"], 0.01);
    }

    #[test]
    fn overrides_beat_the_file() {
        let o = Overrides::parse(&["fit.girder.slice_spacing=0.25".into(), "project.name=Dade".into()]).unwrap();
        let c = parse(Path::new("a.toml"), "[fit.girder]\nslice_spacing = 1.0\n", &o).unwrap();
        assert_eq!(c.fit.girder.slice_spacing, 0.25);
        assert_eq!(c.project.name, "Dade");
        let bad = Overrides::parse(&["fit.girder.nope=1".into()]).unwrap();
        let e = parse(Path::new("a.toml"), "", &bad).unwrap_err().to_string();
        assert!(e.contains("unknown field `nope`") && e.contains("fit.girder.nope"), "{e}");
        assert!(Overrides::parse(&["novalue".into()]).is_err());
    }
}
