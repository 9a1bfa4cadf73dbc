//! BCF (BIM Collaboration Format) 3.0 and 2.1 archives of the findings of an inspection, so inspectors
//! see them in their BIM viewer, on the elements of the IFC delivery.
//!
//! One topic per missing stretch of railing (report.json `railing_gaps`: a hazard to people, so first
//! and of high priority; it selects the girder the railing stands on), then one per pier standing clear
//! of the soffit (report.json `pier_tops` with `clear`: a settled pier, high priority; it selects the
//! pier), then one per finding (report.json
//! `findings`, most severe first; never the raw clusters or the residue, which are specks): title, a description with the same numbers as the report (region, area,
//! depth, mean and largest deviation, tolerance, confidence and notes), the element's GlobalId (the same [`crate::ifc::guid::derive`]
//! as the IFC, checked to be in the model file), a perspective viewpoint looking at the cluster from above
//! and aside, and a snapshot PNG of the cluster's scan points in deviation colours (or of its bounding box
//! when no deviation cloud is given). Viewpoint coordinates are the IFC's local ones: the world position of
//! the finding less the IfcMapConversion of the model. Deterministic: topic, viewpoint and comment GUIDs are
//! UUIDv5 of the bridge, cluster rank and element; CreationDate is the fixed header time
//! ([`crate::ifc::time_stamp`]); zip entries are stored in order with the DOS epoch as their time.

use super::report::{Finding, InspectReport, PierTop, RailingGap};
use crate::ifc::guid;
use crate::{Error, Result};
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;
use uuid::Uuid;

/// The BCF version written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Version {
    /// BCF 2.1, for viewers that do not read 3.0 yet.
    V2_1,
    /// BCF 3.0.
    #[default]
    V3_0,
}

impl std::str::FromStr for Version {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Version, String> {
        match s {
            "2.1" => Ok(Version::V2_1),
            "3.0" | "3" => Ok(Version::V3_0),
            _ => Err(format!("unknown BCF version '{s}' (use 3.0 or 2.1)")),
        }
    }
}

impl Version {
    /// The version as BCF's `VersionId` and `asbuilt bcf --version` spell it ("2.1", "3.0").
    pub fn id(self) -> &'static str {
        match self {
            Version::V2_1 => "2.1",
            Version::V3_0 => "3.0",
        }
    }
}

/// The IFC model the findings refer to.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelRef {
    /// File name as referenced from the BCF header.
    pub file_name: String,
    /// IFC GlobalId of the model's IfcProject.
    pub project_guid: String,
    /// Local = R(−θ)·(world − offset): the IfcMapConversion eastings, northings and height, m.
    pub offset: [f64; 3],
    /// The IfcMapConversion x axis (cos θ, sin θ of the local x axis in world E/N).
    pub x_axis: [f64; 2],
}

impl ModelRef {
    /// Reads what BCF needs from an IFC written by asbuilt: the IfcMapConversion line (the local frame)
    /// and, for each GlobalId in `guids`, that it is in the file. Not a STEP reader: asbuilt's own files
    /// only, one instance per line.
    pub fn from_ifc(path: &Path, bridge: &str, guids: &[String]) -> Result<ModelRef> {
        let text =
            std::fs::read_to_string(crate::base::atomic::pending(path)).map_err(|e| Error::io(path, "read", e))?;
        let conv = text
            .lines()
            .find_map(|l| l.split_once("=IFCMAPCONVERSION(").map(|(_, rest)| rest.trim_end_matches(");").to_string()));
        let v: Vec<f64> = match conv {
            Some(conv) => {
                let v: Vec<f64> =
                    conv.split(',').skip(2).map(|s| s.trim().parse::<f64>().unwrap_or(f64::NAN)).collect();
                if v.len() < 5 || v[..5].iter().any(|x| !x.is_finite()) {
                    return Err(Error::in_file(path, format!("cannot read IFCMAPCONVERSION({conv})")));
                }
                v
            }
            // Without a CRS asbuilt writes no IfcMapConversion: the local origin is in 'Asbuilt_Project'.
            None => {
                let property = |name: &str| {
                    let key = format!("IFCPROPERTYSINGLEVALUE('{name}',$,");
                    text.lines()
                        .find_map(|l| l.split_once(&key))
                        .and_then(|(_, rest)| rest.split_once('('))
                        .and_then(|(_, rest)| rest.split_once(')'))
                        .and_then(|(x, _)| x.trim().parse::<f64>().ok())
                };
                match (property("LocalOriginEastings"), property("LocalOriginNorthings"), property("LocalOriginHeight"))
                {
                    (Some(e), Some(n), Some(h)) => {
                        let (sin, cos) = property("LocalRotation").unwrap_or(0.0).sin_cos();
                        vec![e, n, h, cos, sin]
                    }
                    _ => {
                        return Err(Error::in_file(
                            path,
                            "no IFCMAPCONVERSION and no local origin: not an IFC file written by asbuilt",
                        ));
                    }
                }
            }
        };
        let project_guid = guid::derive(bridge, "project");
        for g in std::iter::once(&project_guid).chain(guids) {
            if !text.contains(&format!("('{g}',")) {
                return Err(Error::in_file(
                    path,
                    format!(
                        "GlobalId {g} of bridge '{bridge}' is not in the model: was it written from the same elements?"
                    ),
                ));
            }
        }
        let file_name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        Ok(ModelRef { file_name, project_guid, offset: [v[0], v[1], v[2]], x_axis: [v[3], v[4]] })
    }

    /// World (E, N, H) → model-local coordinates.
    pub fn to_local(&self, w: [f64; 3]) -> [f64; 3] {
        let (dx, dy) = (w[0] - self.offset[0], w[1] - self.offset[1]);
        let n = self.x_axis[0].hypot(self.x_axis[1]).max(1e-12);
        let (c, s) = (self.x_axis[0] / n, self.x_axis[1] / n);
        [c * dx + s * dy, -s * dx + c * dy, w[2] - self.offset[2]]
    }
}

/// A scan point of a snapshot: world position and colour.
pub type ColouredPoint = ([f64; 3], [u8; 3]);

/// One topic as written (for the caller's summary and tests).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Topic {
    /// The topic's UUID (stable for the same bridge and finding).
    pub guid: String,
    /// The topic title, e.g. "Recess pier_2: left side, 1.2–2.0 m above its base -35 mm over 0.42 m² (out of
    /// tolerance)".
    pub title: String,
    /// IFC GlobalId of the element the topic selects.
    pub element_guid: String,
}

/// Stable UUID of a BCF object.
fn uuid(bridge: &str, key: &str) -> String {
    Uuid::new_v5(&guid::namespace(), format!("{bridge}\u{0}bcf/{key}").as_bytes()).to_string()
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// The topic text: the finding's figures as report.json has them.
fn description(report: &InspectReport, f: &Finding) -> String {
    let mut d = format!(
        "Finding {} of {}: {} on {}, {} ({} points, {:.0} points/m²). Area {:.2} m²; depth {:+.1} mm (median), mean {:+.1} mm, largest {:+.1} mm at E {:.3} N {:.3} H {:.3}; tolerance ±{:.0} mm ({}), {}; severity {:.2}; confidence {}.",
        f.rank,
        report.findings.len(),
        f.direction,
        f.element,
        f.region,
        f.points,
        f.density_per_m2,
        f.area_m2,
        f.depth_mm,
        f.mean_mm,
        f.max_mm,
        f.max_at[0],
        f.max_at[1],
        f.max_at[2],
        f.tolerance_mm,
        report.parameters.tolerances.class,
        if f.out_of_tolerance { "out of tolerance" } else { "within tolerance" },
        f.severity,
        f.confidence
    );
    for n in &f.notes {
        let _ = write!(d, " Note: {n}.");
    }
    d
}

/// What a topic's viewpoint and snapshot look at: a centre and a box, world E, N, H.
pub struct Focus {
    /// What the camera looks at.
    pub centre: [f64; 3],
    /// Largest side of the box, m.
    pub size: f64,
    /// Lowest corner of the box.
    pub min: [f64; 3],
    /// Highest corner of the box.
    pub max: [f64; 3],
}

impl From<&Finding> for Focus {
    fn from(f: &Finding) -> Focus {
        Focus { centre: f.centre, size: f.extent_m.iter().fold(0.0f64, |m, v| m.max(*v)), min: f.min, max: f.max }
    }
}

/// Height of the box a railing gap's snapshot outlines, m: a railing's.
const RAILING_HEIGHT: f64 = 1.1;

impl From<&RailingGap> for Focus {
    fn from(g: &RailingGap) -> Focus {
        let min = [0, 1, 2].map(|k| g.from[k].min(g.to[k]));
        let mut max = [0, 1, 2].map(|k| g.from[k].max(g.to[k]));
        max[2] += RAILING_HEIGHT;
        Focus { centre: g.centre, size: g.length_m, min, max }
    }
}

impl From<&PierTop> for Focus {
    fn from(p: &PierTop) -> Focus {
        let size = (0..2).map(|k| (p.max[k] - p.min[k]).abs()).fold(0.0f64, f64::max);
        Focus { centre: p.centre, size, min: p.min, max: p.max }
    }
}

/// The piers that stand clear of the soffit, in report order.
pub fn clear_piers(report: &InspectReport) -> impl Iterator<Item = &PierTop> {
    report.pier_tops.iter().filter(|p| p.clear)
}

/// The ids of the elements the topics select, in topic order: the first girder element for each railing
/// gap (the railing stands on it), each pier clear of the soffit, then each finding's element.
pub fn topic_elements(report: &InspectReport) -> Vec<String> {
    let girder = report.elements.iter().find(|e| e.class == crate::element::ElementClass::Girder);
    let gaps = girder.map(|g| vec![g.id.clone(); report.railing_gaps.len()]).unwrap_or_default();
    gaps.into_iter()
        .chain(clear_piers(report).map(|p| p.element.clone()))
        .chain(report.findings.iter().map(|f| f.element.clone()))
        .collect()
}

/// The text of a pier-top topic.
fn pier_description(p: &PierTop) -> String {
    format!(
        "{} stands {:.0} mm clear of the soffit (median of the sides measured: {}); a pier built into the girder runs up into it. Settled, or the girder lifted off it: check the bearing area and the levels.{}{}",
        p.name,
        p.gap_mm.unwrap_or(0.0),
        p.sides_text(),
        p.resolution_mm
            .map_or(String::new(), |r| format!(" Gaps under {r:.0} mm cannot be told from none in this scan.")),
        p.folded_note()
    )
}

/// The text of a railing gap's topic.
fn railing_description(report: &InspectReport, k: usize, g: &RailingGap) -> String {
    format!(
        "Railing gap {} of {}: no railing on the {}, {:.2} m long, from E {:.3} N {:.3} to E {:.3} N {:.3}; the deck edge below was seen along {:.0} % of it, so the railing would have been seen.",
        k + 1,
        report.railing_gaps.len(),
        g.region,
        g.length_m,
        g.from[0],
        g.from[1],
        g.to[0],
        g.to[1],
        g.deck_edge_seen_pct
    )
}

/// The camera: from above and aside of the focus, far enough to see all of it.
fn camera(model: &ModelRef, c: &Focus) -> ([f64; 3], [f64; 3], [f64; 3]) {
    let target = model.to_local(c.centre);
    let size = c.size;
    let dist = 2.0 * size + 8.0;
    let from: [f64; 3] = [-0.55, -0.65, 0.52];
    let n = (from[0] * from[0] + from[1] * from[1] + from[2] * from[2]).sqrt();
    let eye = [0, 1, 2].map(|k| target[k] + dist * from[k] / n);
    let dir = [0, 1, 2].map(|k| -from[k] / n);
    // Up: world z made perpendicular to the view direction.
    let dz = dir[2];
    let up = [-dz * dir[0], -dz * dir[1], 1.0 - dz * dir[2]];
    let un = (up[0] * up[0] + up[1] * up[1] + up[2] * up[2]).sqrt();
    (eye, dir, up.map(|v| v / un))
}

fn xyz(tag: &str, v: [f64; 3]) -> String {
    format!("<{tag}><X>{}</X><Y>{}</Y><Z>{}</Z></{tag}>", v[0], v[1], v[2])
}

fn viewpoint(version: Version, guid_vp: &str, element: &str, eye: [f64; 3], dir: [f64; 3], up: [f64; 3]) -> String {
    let aspect = if version == Version::V3_0 { "<AspectRatio>1.3333333333333333</AspectRatio>" } else { "" };
    format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<VisualizationInfo Guid=\"{guid_vp}\">\n  <Components>\n    <Selection>\n      <Component IfcGuid=\"{element}\"/>\n    </Selection>\n    <Visibility DefaultVisibility=\"true\"/>\n  </Components>\n  <PerspectiveCamera>{}{}{}<FieldOfView>60</FieldOfView>{aspect}</PerspectiveCamera>\n</VisualizationInfo>\n",
        xyz("CameraViewPoint", eye),
        xyz("CameraDirection", dir),
        xyz("CameraUpVector", up)
    )
}

struct TopicXml<'a> {
    guid: &'a str,
    title: &'a str,
    description: &'a str,
    date: &'a str,
    element_class: &'a str,
    viewpoint_guid: &'a str,
    /// Position in the archive, 1 = first.
    index: usize,
    high_priority: bool,
}

fn markup(version: Version, model: &ModelRef, date: &str, t: &TopicXml) -> String {
    let (g, title, desc) = (t.guid, esc(t.title), esc(t.description));
    let file = match version {
        Version::V3_0 => format!(
            "  <Header>\n    <Files>\n      <File IfcProject=\"{}\" IsExternal=\"true\">\n        <Filename>{}</Filename>\n        <Date>{date}</Date>\n        <Reference>{}</Reference>\n      </File>\n    </Files>\n  </Header>\n",
            model.project_guid,
            esc(&model.file_name),
            esc(&model.file_name)
        ),
        Version::V2_1 => format!(
            "  <Header>\n    <File IfcProject=\"{}\" isExternal=\"true\">\n      <Filename>{}</Filename>\n      <Date>{date}</Date>\n      <Reference>{}</Reference>\n    </File>\n  </Header>\n",
            model.project_guid,
            esc(&model.file_name),
            esc(&model.file_name)
        ),
    };
    let vp = format!(
        "<ViewPoint Guid=\"{}\"><Viewpoint>viewpoint.bcfv</Viewpoint><Snapshot>snapshot.png</Snapshot></ViewPoint>",
        t.viewpoint_guid
    );
    let labels = match version {
        Version::V3_0 => format!("    <Labels><Label>asbuilt</Label><Label>{}</Label></Labels>\n", t.element_class),
        Version::V2_1 => format!("    <Labels>asbuilt</Labels>\n    <Labels>{}</Labels>\n", t.element_class),
    };
    let head = format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<Markup>\n{file}  <Topic Guid=\"{g}\" TopicType=\"Issue\" TopicStatus=\"Open\">\n    <Title>{title}</Title>\n    <Priority>{}</Priority>\n",
        if t.high_priority { "High" } else { "Normal" }
    );
    let index = if version == Version::V2_1 { format!("    <Index>{}</Index>\n", t.index) } else { String::new() };
    let body = format!(
        "{labels}    <CreationDate>{}</CreationDate>\n    <CreationAuthor>asbuilt</CreationAuthor>\n    <Description>{desc}</Description>\n",
        t.date
    );
    match version {
        Version::V3_0 => format!("{head}{body}    <Viewpoints>{vp}</Viewpoints>\n  </Topic>\n</Markup>\n"),
        Version::V2_1 => format!(
            "{head}{index}{body}  </Topic>\n  <Viewpoints Guid=\"{}\"><Viewpoint>viewpoint.bcfv</Viewpoint><Snapshot>snapshot.png</Snapshot></Viewpoints>\n</Markup>\n",
            t.viewpoint_guid
        ),
    }
}

fn version_file(version: Version) -> String {
    match version {
        Version::V3_0 => "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<Version VersionId=\"3.0\"/>\n".into(),
        Version::V2_1 => "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<Version VersionId=\"2.1\">\n  <DetailedVersion>2.1</DetailedVersion>\n</Version>\n".into(),
    }
}

fn extensions() -> String {
    "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<Extensions>\n  <TopicTypes><TopicType>Issue</TopicType></TopicTypes>\n  <TopicStatuses><TopicStatus>Open</TopicStatus><TopicStatus>Closed</TopicStatus></TopicStatuses>\n  <Priorities><Priority>High</Priority><Priority>Normal</Priority></Priorities>\n  <TopicLabels><TopicLabel>asbuilt</TopicLabel><TopicLabel>girder</TopicLabel><TopicLabel>pier</TopicLabel><TopicLabel>foundation</TopicLabel><TopicLabel>terrain</TopicLabel><TopicLabel>railing</TopicLabel></TopicLabels>\n  <Users><User>asbuilt</User></Users>\n  <SnippetTypes/>\n  <Stages/>\n</Extensions>\n".into()
}

/// Snapshot size, pixels.
const SNAPSHOT: (u32, u32) = (320, 240);

/// A PNG of the finding seen along the viewpoint's direction: its scan points in their deviation colour
/// (2×2 pixels each, farther ones first) or, without points, its bounding box edges.
pub fn snapshot(model: &ModelRef, c: &Focus, points: &[ColouredPoint]) -> Result<Vec<u8>> {
    let (_, dir, up) = camera(model, c);
    let right = [dir[1] * up[2] - dir[2] * up[1], dir[2] * up[0] - dir[0] * up[2], dir[0] * up[1] - dir[1] * up[0]];
    let centre = model.to_local(c.centre);
    let project = |w: [f64; 3]| {
        let l = model.to_local(w);
        let d = [l[0] - centre[0], l[1] - centre[1], l[2] - centre[2]];
        let dot = |a: [f64; 3]| a[0] * d[0] + a[1] * d[1] + a[2] * d[2];
        (dot(right), dot(up), dot(dir))
    };
    let mut marks: Vec<(f64, f64, f64, [u8; 3])> = points
        .iter()
        .map(|(w, rgb)| {
            let (x, y, z) = project(*w);
            (x, y, z, *rgb)
        })
        .collect();
    if marks.is_empty() {
        let (lo, hi) = (c.min, c.max);
        for k in 0..=40 {
            let t = k as f64 / 40.0;
            for (a, b) in box_edges(lo, hi) {
                let p = [0, 1, 2].map(|i| a[i] + t * (b[i] - a[i]));
                let (x, y, z) = project(p);
                marks.push((x, y, z, [200, 30, 30]));
            }
        }
    }
    let (w, h) = SNAPSHOT;
    let half = marks.iter().fold(0.5f64, |m, p| m.max(p.0.abs() * 0.75).max(p.1.abs())) * 1.1;
    let scale = (h as f64 / 2.0) / half;
    let mut img = vec![245u8; (w * h * 3) as usize];
    marks.sort_by(|a, b| b.2.total_cmp(&a.2));
    for (x, y, _, rgb) in marks {
        let px = (w as f64 / 2.0 + x * scale).round() as i64;
        let py = (h as f64 / 2.0 - y * scale).round() as i64;
        for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
            let (u, v) = (px + dx, py + dy);
            if (0..w as i64).contains(&u) && (0..h as i64).contains(&v) {
                let i = ((v as u32 * w + u as u32) * 3) as usize;
                img[i..i + 3].copy_from_slice(&rgb);
            }
        }
    }
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let png = |e: png::EncodingError| Error::internal(format!("BCF snapshot: PNG encoding into memory: {e}"));
        let mut writer = enc.write_header().map_err(png)?;
        writer.write_image_data(&img).map_err(png)?;
    }
    Ok(out)
}

fn box_edges(lo: [f64; 3], hi: [f64; 3]) -> Vec<([f64; 3], [f64; 3])> {
    let corner = |i: usize| {
        [
            if i & 1 == 0 { lo[0] } else { hi[0] },
            if i & 2 == 0 { lo[1] } else { hi[1] },
            if i & 4 == 0 { lo[2] } else { hi[2] },
        ]
    };
    (0..8)
        .flat_map(|i| [1, 2, 4].into_iter().filter(move |b| i & b == 0).map(move |b| (corner(i), corner(i | b))))
        .collect()
}

/// Writes the BCF archive of `report`'s findings on `model` to `path` (all or nothing). `date` is the ISO
/// 8601 creation date; `points(k)` gives the scan points of the snapshot of finding `k` (its index in
/// `report.findings`; may be empty).
pub fn write(
    path: &Path,
    version: Version,
    report: &InspectReport,
    model: &ModelRef,
    date: &str,
    points: impl Fn(usize) -> Vec<ColouredPoint>,
) -> Result<Vec<Topic>> {
    let date = if date.ends_with('Z') { date.to_string() } else { format!("{date}Z") };
    let mut buf = std::io::Cursor::new(Vec::new());
    let mut topics = Vec::new();
    {
        let mut zip = zip::ZipWriter::new(&mut buf);
        let opts = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated)
            .last_modified_time(zip::DateTime::default());
        let mut put = |name: &str, bytes: &[u8]| -> Result<()> {
            zip.start_file(name, opts)
                .and_then(|_| zip.write_all(bytes).map_err(Into::into))
                .map_err(|e| Error::internal(format!("{}: zip into memory: {e}", path.display())))
        };
        put("bcf.version", version_file(version).as_bytes())?;
        if version == Version::V3_0 {
            put("extensions.xml", extensions().as_bytes())?;
        }
        let elements = topic_elements(report);
        let mut topic = |key: String,
                         title: String,
                         desc: String,
                         element: &str,
                         class: &str,
                         focus: Focus,
                         pts: &[ColouredPoint]| {
            let topic_guid = uuid(&report.bridge, &key);
            let vp_guid = uuid(&report.bridge, &format!("{key}/viewpoint"));
            let element_guid = guid::derive(&report.bridge, element);
            let index = topics.len() + 1;
            let t = TopicXml {
                guid: &topic_guid,
                title: &title,
                description: &desc,
                date: &date,
                element_class: class,
                viewpoint_guid: &vp_guid,
                index,
                high_priority: index == 1 || key.starts_with("railing/") || key.starts_with("pier-top/"),
            };
            let (eye, dir, up) = camera(model, &focus);
            put(&format!("{topic_guid}/markup.bcf"), markup(version, model, &date, &t).as_bytes())?;
            put(
                &format!("{topic_guid}/viewpoint.bcfv"),
                viewpoint(version, &vp_guid, &element_guid, eye, dir, up).as_bytes(),
            )?;
            put(&format!("{topic_guid}/snapshot.png"), &snapshot(model, &focus, pts)?)?;
            topics.push(Topic { guid: topic_guid, title, element_guid });
            Ok::<(), Error>(())
        };
        for (k, (g, element)) in report.railing_gaps.iter().zip(&elements).enumerate() {
            let title = format!("Missing railing: {}, {:.1} m", g.region, g.length_m);
            let key = format!("railing/{}/{:.3}", g.side, g.from_chainage);
            topic(key, title, railing_description(report, k, g), element, "railing", Focus::from(g), &[])?;
        }
        let piers = clear_piers(report).zip(&elements[report.railing_gaps.len()..]);
        for (p, element) in piers {
            let title = format!("Pier clear of the soffit: {}, {:.0} mm", p.name, p.gap_mm.unwrap_or(0.0));
            topic(format!("pier-top/{}", p.element), title, pier_description(p), element, "pier", Focus::from(p), &[])?;
        }
        for (k, c) in report.findings.iter().enumerate() {
            let title = format!(
                "{} {}: {} {:+.0} mm over {:.2} m² ({})",
                capital(&c.direction),
                c.element,
                c.region,
                c.depth_mm,
                c.area_m2,
                if c.out_of_tolerance { "out of tolerance" } else { "within tolerance" }
            );
            let key = format!("finding/{}/{}", c.rank, c.element);
            let class = format!("{:?}", c.class).to_lowercase();
            topic(key, title, description(report, c), &c.element, &class, Focus::from(c), &points(k))?;
        }
        zip.finish().map_err(|e| Error::internal(format!("{}: zip into memory: {e}", path.display())))?;
    }
    crate::base::atomic::write_bytes(path, &buf.into_inner())?;
    Ok(topics)
}

fn capital(s: &str) -> String {
    let mut c = s.chars();
    c.next().map_or_else(String::new, |f| f.to_uppercase().chain(c).collect())
}

/// Most points drawn in one snapshot (evenly thinned beyond).
const SNAPSHOT_POINTS: usize = 20_000;

/// The coloured scan points (deviation.ply colours) within 0.5 m of each finding's bounding box, one pass.
pub fn finding_points(cloud: &crate::cloud::PointCloud, clusters: &[Finding]) -> Vec<Vec<ColouredPoint>> {
    let mut out = vec![Vec::new(); clusters.len()];
    let Some(rgb) = cloud.rgb() else { return out };
    const MARGIN: f64 = 0.5;
    for (i, colour) in rgb.iter().enumerate().take(cloud.len()) {
        let w = cloud.world(i);
        for (c, pts) in clusters.iter().zip(out.iter_mut()) {
            if (0..3).all(|k| w[k] >= c.min[k] - MARGIN && w[k] <= c.max[k] + MARGIN) {
                pts.push((w, colour.map(|v| (v >> 8) as u8)));
            }
        }
    }
    for pts in &mut out {
        if pts.len() > SNAPSHOT_POINTS {
            let step = pts.len().div_ceil(SNAPSHOT_POINTS);
            *pts = pts.iter().step_by(step).copied().collect();
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn local_frame_inverts_the_map_conversion() {
        let (s, c) = 0.5f64.sin_cos();
        let m = ModelRef {
            file_name: "b.ifc".into(),
            project_guid: "x".into(),
            offset: [500000.0, 6600000.0, 200.0],
            x_axis: [c, s],
        };
        let local = [12.5, -3.0, 4.0];
        let world = [500000.0 + c * local[0] - s * local[1], 6600000.0 + s * local[0] + c * local[1], 204.0];
        let back = m.to_local(world);
        assert!((0..3).all(|k| (back[k] - local[k]).abs() < 1e-9), "{back:?}");
    }

    #[test]
    fn versions_parse_and_uuids_are_stable() {
        assert_eq!("2.1".parse::<Version>().unwrap(), Version::V2_1);
        assert!("2.0".parse::<Version>().is_err());
        assert_eq!(uuid("B", "finding/1/pier_1"), uuid("B", "finding/1/pier_1"));
        assert_ne!(uuid("B", "finding/1/pier_1"), uuid("B", "finding/2/pier_1"));
        assert_eq!(esc("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
    }
}
