//! The pictures of the page, drawn from the scan once: the local position of every point and its deviation
//! in units of its element's tolerance are computed here and shared by every picture.

use super::raster::{Frame, Placement, Plane, View, principal_direction, raster};
use super::scene::{self, Scene};
use super::section_plot::{self, SectionPlot};
use crate::cloud::PointCloud;
use crate::element::ElementClass;
use crate::inspect::report::InspectReport;
use crate::inspect::{Deviations, Reference, primary};
use rayon::prelude::*;

/// A picture with numbered marks over it (pixel positions, the number shown).
pub struct Marked {
    /// The picture.
    pub view: View,
    /// Each mark's number (the cluster's, from 1) and pixel.
    pub marks: Vec<(usize, [f64; 2])>,
}

/// Every picture of the page.
pub struct Figures {
    /// The whole scan in plan, along the bridge axis × across (appendix).
    pub plan: View,
    /// The whole scan in elevation, along the bridge axis × height (appendix).
    pub elevation: View,
    /// The summary's picture: the bridge in elevation, the ground under it, the out-of-tolerance clusters
    /// marked at their largest gaps.
    pub thumbnail: Marked,
    /// One small picture per element of the report, in its order: a girder segment in elevation along
    /// the bridge, a pier or footing in elevation along its own largest spread (a wall's face), the
    /// terrain in plan.
    pub elements: Vec<View>,
    /// One 2D compare figure per section of the report, in its order.
    pub sections: Vec<SectionPlot>,
    /// The 3D view's data.
    pub scene: Scene,
}

/// The overview pictures' size.
const OVERVIEW: Frame = Frame { width: 1000, height: 600, min: 40 };
/// The summary thumbnail's size.
const THUMBNAIL: Frame = Frame { width: 720, height: 240, min: 40 };
/// An element card's picture size.
const CARD: Frame = Frame { width: 220, height: 130, min: 24 };

/// The scan as the pictures see it.
struct Drawn {
    /// Local position of every point.
    local: Vec<[f64; 3]>,
    /// Deviation in tolerances of every primary point, NaN for the others (drawn grey).
    t: Vec<f64>,
    /// Compared points per element, in point order.
    by_element: Vec<Vec<u32>>,
}

impl Drawn {
    fn new(
        reference: &Reference,
        cloud: &PointCloud,
        d: &Deviations,
        structural: Option<&[bool]>,
        tol: &[f64],
    ) -> Drawn {
        let n = cloud.len();
        let local: Vec<[f64; 3]> = (0..n).into_par_iter().map(|i| reference.local_of(cloud, i)).collect();
        let t = (0..n)
            .into_par_iter()
            .map(|i| if primary(d, structural, i) { d.distance[i] / tol[d.element[i] as usize] } else { f64::NAN })
            .collect();
        let mut by_element = vec![Vec::new(); reference.elements.len()];
        for (i, &e) in d.element.iter().enumerate() {
            if let Some(v) = by_element.get_mut(e as usize) {
                v.push(i as u32);
            }
        }
        Drawn { local, t, by_element }
    }

    /// The compared points of the elements of `classes`, in point order.
    fn of_classes(&self, reference: &Reference, classes: &[ElementClass]) -> Vec<u32> {
        let mut idx: Vec<u32> = reference
            .elements
            .iter()
            .zip(&self.by_element)
            .filter(|(e, _)| classes.contains(&e.class))
            .flat_map(|(_, v)| v.iter().copied())
            .collect();
        idx.sort_unstable();
        idx
    }

    fn raster(&self, idx: &[u32], plane: Plane, frame: Frame) -> (View, Placement) {
        raster(&self.local, &self.t, idx, plane, frame)
    }
}

/// Every picture of the page of `report`.
pub fn figures(
    reference: &Reference,
    cloud: &PointCloud,
    d: &Deviations,
    structural: Option<&[bool]>,
    tol: &[f64],
    report: &InspectReport,
) -> Figures {
    let drawn = Drawn::new(reference, cloud, d, structural, tol);
    let all: Vec<u32> = (0..cloud.len() as u32).collect();
    // The girder's points give the bridge axis (the terrain around it may spread wider the other way).
    let girder = drawn.of_classes(reference, &[ElementClass::Girder]);
    let compared: Vec<u32> = all.iter().copied().filter(|&i| d.compared(i as usize)).collect();
    let axis = [&girder, &compared, &all].into_iter().find(|v| v.len() >= 2).unwrap_or(&all);
    let along = principal_direction(&drawn.local, axis);
    let (plan, _) = drawn.raster(&all, Plane::plan(along), OVERVIEW);
    let (elevation, _) = drawn.raster(&all, Plane::elevation(along), OVERVIEW);
    let thumbnail = thumbnail(reference, &drawn, &compared, along, report);
    let elements = reference
        .elements
        .iter()
        .zip(&drawn.by_element)
        .map(|(e, idx)| {
            let plane = match e.class {
                ElementClass::Terrain => Plane::plan(along),
                // A segment is wider than long: its own spread would show the cross-section.
                ElementClass::Girder => Plane::elevation(along),
                ElementClass::Pier | ElementClass::Foundation | ElementClass::Other => {
                    Plane::elevation(principal_direction(&drawn.local, idx))
                }
            };
            drawn.raster(idx, plane, CARD).0
        })
        .collect();
    let sections =
        report.sections.iter().map(|s| section_plot::plot(s, reference, &drawn.local, &drawn.t, d)).collect();
    let scene = scene::scene(reference, report, &drawn.local, &drawn.t, d);
    Figures { plan, elevation, thumbnail, elements, sections, scene }
}

/// The bridge in elevation over the length of its structure (the ground beyond left out), its clusters
/// marked.
fn thumbnail(
    reference: &Reference,
    drawn: &Drawn,
    compared: &[u32],
    along: [f64; 2],
    report: &InspectReport,
) -> Marked {
    let plane = Plane::elevation(along);
    let structure = drawn.of_classes(reference, &[ElementClass::Girder, ElementClass::Pier, ElementClass::Foundation]);
    let (lo, hi) = structure
        .iter()
        .map(|&i| plane.uv(&drawn.local[i as usize])[0])
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), u| (lo.min(u), hi.max(u)));
    let idx: Vec<u32> = if structure.is_empty() {
        compared.to_vec()
    } else {
        let within = |i: &u32| (lo..=hi).contains(&plane.uv(&drawn.local[*i as usize])[0]);
        compared.iter().copied().filter(within).collect()
    };
    let (view, place) = drawn.raster(&idx, plane, THUMBNAIL);
    let marks = report
        .clusters
        .iter()
        .enumerate()
        .filter_map(|(k, c)| {
            let [u, v] = plane.uv(&reference.frame.to_local(c.max_gap_at));
            let px = place.pixel(u, v);
            place.holds(px).then_some((k + 1, px))
        })
        .collect();
    Marked { view, marks }
}
