//! IFC4X3 ADD2 only: the girder alignment (business layout and geometry).
//!
//! The girder segments are not also written as their sections swept along it (IfcSectionedSolidHorizontal)
//! any more. Both engines were measured on that second representation: web-ifc 0.0.81 meshes the sweep
//! closed with the tessellated body's volume (3 123.58 m³ against 3 123.58 m³ for the sample's first
//! segment), so the sweep was right; IfcOpenShell 0.9 meshes it open (the start cap doubled and a stray
//! cap inside, reproduced by tests/data/sectioned_solid_defect.ifc, a plain square swept along a line), so
//! its volumes were wrong. And neither engine skips a second representation, whatever its identifier
//! ('Body', 'Body-FallBack', 'Reference', 'Surface' all meshed, measured): every girder was drawn twice.
//! One 'Body', the closed tessellation both mesh the same, is what every viewer can show. Attribute orders: the IFC4X3_ADD2 schema compiled into IfcOpenShell 0.9;
//! the curve mapping follows IfcOpenShell's own alignment API (`ifcopenshell.api.alignment`: an IfcLine of
//! unit direction or an IfcCircle at the origin, placed by an IfcAxis2Placement2D per segment; a gradient segment's length is its run
//! divided by cos(atan(gradient))), which is what its geometry kernel tessellates.

use super::alignment::{Alignment, PlanPiece, wrap};
use super::doc::{Doc, R};
use super::entities::*;
use super::step::{Enum, Id};
use crate::element::ElementClass;
use crate::model::Solid;
use crate::model::semantics::Schema;

impl Doc<'_> {
    /// IFC4X3: writes the girder alignment of the element definitions (or, for definitions without one,
    /// fits it to the modelled girder); returns the IfcAlignment (aggregated to the project by the caller,
    /// referenced in `site` here). `None` in IFC4 or with neither an alignment nor girder sections.
    pub(super) fn alignment(&mut self, site: Id, placement_rel_to: Id) -> R<Option<Id>> {
        if self.schema != Schema::Ifc4x3 {
            return Ok(None);
        }
        let (a, source) = match &self.model.alignment {
            Some(def) => (Alignment::from_def(def, &self.model.frame), ""),
            None => {
                let mut girder: Vec<&Solid> =
                    self.model.solids.iter().filter(|s| s.class == ElementClass::Girder).collect();
                girder.sort_by_key(|s| s.index);
                let Some(a) = Alignment::fit(&girder) else { return Ok(None) };
                (a, "; fitted at export: the element definitions hold no alignment")
            }
        };
        let (footprint, axis) = self.alignment_curves(&a)?;
        let context = self.shared.axis_context.unwrap_or(self.shared.body_context);
        let axis_rep = self.f.add(IfcShapeRepresentation {
            context_of_items: context,
            representation_identifier: Some("Axis".into()),
            representation_type: Some("Curve3D".into()),
            items: vec![axis],
        })?;
        let footprint_rep = self.f.add(IfcShapeRepresentation {
            context_of_items: context,
            representation_identifier: Some("FootPrint".into()),
            representation_type: Some("Curve2D".into()),
            items: vec![footprint],
        })?;
        let shape = self.f.add(IfcProductDefinitionShape {
            name: None,
            description: None,
            representations: vec![axis_rep, footprint_rep],
        })?;
        let placement = self.placement(Some(placement_rel_to))?;
        let arcs = a.plan.iter().filter(|p| p.radius != 0.0).count();
        let description = format!(
            "Fitted to the girder sections: plan of {} line and {arcs} circular arc pieces through their centroids (largest offset {:.3} m), crown heights by one gradient per girder segment (largest residual {:.3} m){source}",
            a.plan.len() - arcs,
            a.plan_residual,
            a.height_residual
        );
        let alignment = self.f.add(IfcAlignment {
            global_id: self.guid("alignment"),
            owner_history: None,
            name: Some("Girder axis".into()),
            description: Some(description),
            object_type: None,
            object_placement: Some(placement),
            representation: Some(shape),
            predefined_type: None,
        })?;
        let horizontal = self.horizontal_layout(&a)?;
        let vertical = self.vertical_layout(&a)?;
        self.nest("alignment", alignment, vec![horizontal, vertical])?;
        self.reference("alignment", site, vec![alignment])?;
        self.alignment = Some((a, axis));
        Ok(Some(alignment))
    }

    fn point_2d(&mut self, p: [f64; 2]) -> R<Id> {
        self.f.add(IfcCartesianPoint { coordinates: p.to_vec() })
    }

    /// A curve segment `length` long placed at `at` heading `dir` (unit vector): along a unit line, or, for
    /// a non-zero signed `radius`, along a circle of that radius centred on the origin — the curve
    /// segment's placement puts the parent curve's start on `at` (IfcOpenShell's alignment mapping writes
    /// the arc the same way: the circle at the origin, the length signed by the turn).
    fn curve_segment(
        &mut self,
        at: [f64; 2],
        dir: [f64; 2],
        length: f64,
        radius: f64,
        transition: &'static str,
    ) -> R<Id> {
        let location = self.point_2d(at)?;
        let ref_direction = Some(self.f.add(IfcDirection { direction_ratios: dir.to_vec() })?);
        let placement = self.f.add(IfcAxis2Placement2D { location, ref_direction })?;
        let origin = self.point_2d([0.0, 0.0])?;
        let x = self.f.add(IfcDirection { direction_ratios: vec![1.0, 0.0] })?;
        let parent_curve = if radius == 0.0 {
            let vector = self.f.add(IfcVector { orientation: x, magnitude: 1.0 })?;
            self.f.add(IfcLine { pnt: origin, dir: vector })?
        } else {
            let position = self.f.add(IfcAxis2Placement2D { location: origin, ref_direction: Some(x) })?;
            self.f.add(IfcCircle { position, radius: radius.abs() })?
        };
        let segment_length = length_measure(length * if radius < 0.0 { -1.0 } else { 1.0 });
        self.f.add(IfcCurveSegment {
            transition: Enum(transition),
            placement,
            segment_start: length_measure(0.0),
            segment_length,
            parent_curve,
        })
    }

    /// The plan curve (IfcCompositeCurve of the plan pieces) and the 3D axis (IfcGradientCurve over it).
    fn alignment_curves(&mut self, a: &Alignment) -> R<(Id, Id)> {
        let mut plan = Vec::with_capacity(a.plan.len());
        for (k, piece) in a.plan.iter().enumerate() {
            let (sin, cos) = piece.heading.sin_cos();
            let transition = a.plan.get(k + 1).map_or("DISCONTINUOUS", |next| transition(piece, next));
            plan.push(self.curve_segment(piece.start, [cos, sin], piece.length, piece.radius, transition)?);
        }
        let footprint = self.f.add(IfcCompositeCurve { segments: plan, self_intersect: false })?;
        let gradients = a.gradients();
        let mut segments = Vec::with_capacity(gradients.len());
        for (k, g) in gradients.iter().enumerate() {
            let angle = g.gradient.atan();
            let transition = if k + 1 == gradients.len() { "DISCONTINUOUS" } else { "CONTINUOUS" };
            let seg = self.curve_segment(
                [g.start, g.height],
                [angle.cos(), angle.sin()],
                g.length / angle.cos(),
                0.0,
                transition,
            )?;
            segments.push(seg);
        }
        let axis =
            self.f.add(IfcGradientCurve { segments, self_intersect: false, base_curve: footprint, end_point: None })?;
        Ok((footprint, axis))
    }

    fn layout_segment(&mut self, key: String, name: String, design_parameters: Id) -> R<Id> {
        self.f.add(IfcAlignmentSegment {
            global_id: self.guid(&key),
            owner_history: None,
            name: Some(name),
            description: None,
            object_type: None,
            object_placement: None,
            representation: None,
            design_parameters,
        })
    }

    /// IfcAlignmentHorizontal: a LINE or CIRCULARARC per plan piece and the zero-length segment that
    /// closes a layout (IFC 4.3).
    fn horizontal_layout(&mut self, a: &Alignment) -> R<Id> {
        let layout = self.f.add(IfcAlignmentHorizontal {
            global_id: self.guid("alignment/horizontal"),
            owner_history: None,
            name: Some("Horizontal layout".into()),
            description: None,
            object_type: None,
            object_placement: None,
            representation: None,
        })?;
        let (end, end_heading) = a.end();
        let closing = PlanPiece { start: end, heading: end_heading, length: 0.0, radius: 0.0 };
        let mut segments = Vec::new();
        for (k, piece) in a.plan.iter().chain(std::iter::once(&closing)).enumerate() {
            let start_point = self.point_2d(piece.start)?;
            let params = self.f.add(IfcAlignmentHorizontalSegment {
                start_tag: None,
                end_tag: None,
                start_point,
                start_direction: wrap(piece.heading),
                start_radius_of_curvature: piece.radius,
                end_radius_of_curvature: piece.radius,
                segment_length: piece.length,
                gravity_center_line_height: None,
                predefined_type: Enum(if piece.radius == 0.0 { "LINE" } else { "CIRCULARARC" }),
            })?;
            segments.push(self.layout_segment(format!("alignment/horizontal/{k}"), format!("H{}", k + 1), params)?);
        }
        self.nest("alignment/horizontal", layout, segments)?;
        Ok(layout)
    }

    /// IfcAlignmentVertical: one CONSTANTGRADIENT per girder segment and a closing zero-length segment.
    fn vertical_layout(&mut self, a: &Alignment) -> R<Id> {
        let layout = self.f.add(IfcAlignmentVertical {
            global_id: self.guid("alignment/vertical"),
            owner_history: None,
            name: Some("Vertical layout (girder crown)".into()),
            description: None,
            object_type: None,
            object_placement: None,
            representation: None,
        })?;
        let mut pieces: Vec<(f64, f64, f64, f64)> =
            a.gradients().iter().map(|g| (g.start, g.length, g.height, g.gradient)).collect();
        if let Some(&(s, l, h, g)) = pieces.last() {
            pieces.push((s + l, 0.0, h + g * l, g));
        }
        let mut segments = Vec::new();
        for (k, (start, length, height, gradient)) in pieces.into_iter().enumerate() {
            let params = self.f.add(IfcAlignmentVerticalSegment {
                start_tag: None,
                end_tag: None,
                start_dist_along: start,
                horizontal_length: length,
                start_height: height,
                start_gradient: gradient,
                end_gradient: gradient,
                radius_of_curvature: None,
                predefined_type: Enum("CONSTANTGRADIENT"),
            })?;
            segments.push(self.layout_segment(format!("alignment/vertical/{k}"), format!("V{}", k + 1), params)?);
        }
        self.nest("alignment/vertical", layout, segments)?;
        Ok(layout)
    }
}

/// The IfcTransitionCode from one plan piece to the next: where they meet (within 0.1 mm) and whether
/// their headings agree there (within 1e-6 rad).
fn transition(piece: &PlanPiece, next: &PlanPiece) -> &'static str {
    let end = piece.at(piece.length);
    let gap = (end[0] - next.start[0]).hypot(end[1] - next.start[1]);
    let kink = wrap(piece.heading_at(piece.length) - next.heading).abs();
    match (gap < 1e-4, kink < 1e-6) {
        (true, true) => "CONTSAMEGRADIENT",
        (true, false) => "CONTINUOUS",
        _ => "DISCONTINUOUS",
    }
}
