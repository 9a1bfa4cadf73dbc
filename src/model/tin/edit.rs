//! The TIN as it is cleaned: the fitted vertices (never moved) and its triangles, each still in it or gone,
//! and the edits [`super::clean`] makes: walls out, vertices taken out, sliver edges flipped, slivers on
//! the outline cut off. Every edit but a cut is measured against the fitted surface, both ways
//! ([`Fitted::shift`], [`Fitted::covered`]), before it is made.

use super::measure::{Fitted, Tri, plan_area2};
use super::polygon::best_triangulation;
use super::{DISPLAY_MIN_ANGLE_DEG, MAX_SHIFT, MIN_EDGE};
use crate::base::mesh::{DUPLICATE_DISTANCE, Mesh, min_angle_deg, norm, sub};
use std::collections::{BTreeMap, BTreeSet};

/// The TIN being edited.
pub(super) struct Tin<'a> {
    v: &'a [[f64; 3]],
    tris: Vec<Option<[u32; 3]>>,
    /// The largest bound of the surface's shift of the edits made so far, m.
    max_shift: f64,
    /// The slivers cut off the outline.
    cuts: Vec<Cut>,
}

/// Who touches whom in the TIN as it stands: rebuilt after every round of edits.
struct Adjacency {
    /// Vertex → its triangles.
    star: Vec<Vec<usize>>,
    /// Undirected edge (lower index first) → its triangles (one on the outline, else two).
    edges: BTreeMap<(u32, u32), Vec<usize>>,
    /// Vertex → on the outline (an end of an edge with one triangle).
    boundary: Vec<bool>,
}

fn key(a: u32, b: u32) -> (u32, u32) {
    (a.min(b), a.max(b))
}

impl Adjacency {
    fn of(tin: &Tin) -> Adjacency {
        let mut star = vec![Vec::new(); tin.v.len()];
        let mut edges: BTreeMap<(u32, u32), Vec<usize>> = BTreeMap::new();
        for (k, t) in tin.alive() {
            for e in 0..3 {
                star[t[e] as usize].push(k);
                edges.entry(key(t[e], t[(e + 1) % 3])).or_default().push(k);
            }
        }
        let mut boundary = vec![false; tin.v.len()];
        for (&(a, b), _) in edges.iter().filter(|(_, ts)| ts.len() == 1) {
            boundary[a as usize] = true;
            boundary[b as usize] = true;
        }
        Adjacency { star, edges, boundary }
    }

    fn on_outline(&self, a: u32, b: u32) -> bool {
        self.edges.get(&key(a, b)).is_some_and(|ts| ts.len() == 1)
    }

    /// The other triangle on edge a–b, if there is exactly one.
    fn across(&self, a: u32, b: u32, k: usize) -> Option<usize> {
        match self.edges.get(&key(a, b))?.as_slice() {
            [x, y] => Some(if *x == k { *y } else { *x }),
            _ => None,
        }
    }
}

/// What the rounds of edits did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(super) struct Edits {
    /// Vertices taken out.
    pub removed: usize,
    /// Edges flipped.
    pub flipped: usize,
    /// Slivers cut off the outline.
    pub cut: usize,
}

/// A piece of plan the cleaned TIN no longer covers: a wall, a sliver cut off the outline or left out,
/// or the outline corner of a removed vertex.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cut {
    /// Distance of its apex from its longest edge (the chord, for an outline corner), in plan, m.
    pub width: f64,
    /// Length of that edge, in plan, m.
    pub length: f64,
}

impl Cut {
    /// The widest a piece may be: sin 1° of its length, or [`MIN_EDGE`] (see [`super::clean`]).
    pub fn bound(&self) -> f64 {
        (self.length * DISPLAY_MIN_ANGLE_DEG.to_radians().sin()).max(MIN_EDGE)
    }

    /// Its plan area, m² (a triangle's).
    pub fn area(&self) -> f64 {
        self.width * self.length / 2.0
    }
}

/// A change of the TIN: the triangles that go, those that come, and the bound of the surface's shift.
struct Change {
    gone: Vec<usize>,
    new: Vec<[u32; 3]>,
    shift: f64,
    /// The sliver of plan the change takes off the outline, if any.
    cut: Option<Cut>,
}

/// Triangle `t`'s edge `e`, (t[e], t[e + 1]), and the corner opposite it.
fn edge(t: [u32; 3], e: usize) -> (u32, u32, u32) {
    (t[e], t[(e + 1) % 3], t[(e + 2) % 3])
}

impl<'a> Tin<'a> {
    pub(super) fn new(m: &'a Mesh) -> Tin<'a> {
        Tin { v: &m.vertices, tris: m.triangles.iter().copied().map(Some).collect(), max_shift: 0.0, cuts: Vec::new() }
    }

    fn alive(&self) -> impl Iterator<Item = (usize, [u32; 3])> + '_ {
        self.tris.iter().enumerate().filter_map(|(k, t)| t.map(|t| (k, t)))
    }

    fn p(&self, i: u32) -> [f64; 3] {
        self.v[i as usize]
    }

    fn corners(&self, t: [u32; 3]) -> Tri {
        t.map(|i| self.p(i))
    }

    fn angle(&self, t: [u32; 3]) -> f64 {
        min_angle_deg(self.p(t[0]), self.p(t[1]), self.p(t[2]))
    }

    fn length(&self, a: u32, b: u32) -> f64 {
        norm(sub(self.p(a), self.p(b)))
    }

    fn plan_length(&self, a: u32, b: u32) -> f64 {
        let (p, q) = (self.p(a), self.p(b));
        (p[0] - q[0]).hypot(p[1] - q[1])
    }

    fn plan_area2(&self, t: [u32; 3]) -> f64 {
        plan_area2(self.p(t[0]), self.p(t[1]), self.p(t[2]))
    }

    /// The triangles left, in their order.
    pub(super) fn triangles(&self) -> Vec<[u32; 3]> {
        self.alive().map(|(_, t)| t).collect()
    }

    /// The largest bound of the surface's shift of the edits made, m.
    pub(super) fn max_shift(&self) -> f64 {
        self.max_shift
    }

    /// The slivers cut off the outline.
    pub(super) fn cuts(&self) -> &[Cut] {
        &self.cuts
    }

    fn apply(&mut self, c: Change, touched: &mut [bool]) {
        for &k in &c.gone {
            if let Some(t) = self.tris[k].take() {
                t.iter().for_each(|&i| touched[i as usize] = true);
            }
        }
        // The new triangles take the slots of those that went (never more), so the order stays stable.
        for (slot, t) in c.gone.iter().zip(&c.new) {
            self.tris[*slot] = Some(*t);
        }
        self.max_shift = self.max_shift.max(c.shift);
        self.cuts.extend(c.cut);
    }

    /// Takes out the walls: triangles standing on a line in plan, their apex within [`DUPLICATE_DISTANCE`]
    /// of the line through the other two (the vertical steps a fitted TIN has along nearly collinear
    /// outline points). A TIN is a height field and a wall covers no plan area: taking it out moves no
    /// height and uncovers nothing, where any other triangle would have to reach across its step.
    /// Returns how many went.
    pub(super) fn drop_walls(&mut self) -> usize {
        let mut n = 0;
        for k in 0..self.tris.len() {
            let Some(t) = self.tris[k] else { continue };
            let longest = (0..3).map(|e| self.plan_length(t[e], t[(e + 1) % 3])).fold(0.0, f64::max);
            if self.plan_area2(t).abs() <= DUPLICATE_DISTANCE * longest {
                self.cuts.push(self.plan_extent(t));
                self.tris[k] = None;
                n += 1;
            }
        }
        n
    }

    /// One round of edits: the short edges taken out where they can be; when none was, the slivers
    /// fixed. No two edits of a round share a vertex.
    pub(super) fn round(&mut self, fitted: &Fitted) -> Edits {
        let adj = Adjacency::of(self);
        let mut touched = vec![false; self.v.len()];
        let removed = self.remove_short_edges(&adj, fitted, &mut touched);
        if removed > 0 {
            return Edits { removed, ..Edits::default() };
        }
        self.fix_slivers(&adj, fitted, &mut touched)
    }

    /// Each edge shorter than [`MIN_EDGE`]: one of its ends taken out ([`Tin::remove`]), the one whose
    /// hole is filled best.
    fn remove_short_edges(&mut self, adj: &Adjacency, fitted: &Fitted, touched: &mut [bool]) -> usize {
        let mut n = 0;
        for &(a, b) in adj.edges.keys() {
            if self.length(a, b) >= MIN_EDGE {
                continue;
            }
            let best = [a, b]
                .into_iter()
                .filter_map(|x| self.remove(adj, fitted, x, touched, 0.0))
                .max_by(|x, y| x.0.total_cmp(&y.0));
            if let Some((_, change)) = best {
                self.apply(change, touched);
                n += 1;
            }
        }
        n
    }

    /// The current triangles next to the given vertices, other than those in `gone`.
    fn ring(&self, adj: &Adjacency, around: &[u32], gone: &[usize]) -> Vec<Tri> {
        let ks: BTreeSet<usize> = around.iter().flat_map(|&i| adj.star[i as usize].iter().copied()).collect();
        ks.into_iter().filter(|k| !gone.contains(k)).filter_map(|k| self.tris[k]).map(|t| self.corners(t)).collect()
    }

    /// The bound of the surface's shift if triangles `gone` give way to `new` (see [`Fitted`]): vertically
    /// over the new ones; where that is too far, in space, the new ones against the fitted surface and the
    /// fitted surface under the old ones against the new ones and the triangles around. `None` when it
    /// would exceed [`MAX_SHIFT`].
    fn shift(&self, adj: &Adjacency, fitted: &Fitted, gone: &[usize], new: &[[u32; 3]]) -> Option<f64> {
        let vertical: Vec<f64> = new.iter().map(|&t| fitted.vertical(self.corners(t))).collect();
        let worst = vertical.iter().copied().fold(0.0, f64::max);
        if worst <= MAX_SHIFT {
            return Some(worst);
        }
        let mut worst: f64 = 0.0;
        for (&t, &v) in new.iter().zip(&vertical) {
            worst = worst.max(if v <= MAX_SHIFT { v } else { fitted.shift(self.corners(t), MAX_SHIFT)? });
        }
        let around: BTreeSet<u32> = gone.iter().filter_map(|&k| self.tris[k]).flatten().collect();
        let around: Vec<u32> = around.into_iter().collect();
        let mut by: Vec<Tri> = new.iter().map(|&t| self.corners(t)).collect();
        by.extend(self.ring(adj, &around, gone));
        // Over the plan the new triangles cover: all the old ones did, less a sliver cut off the outline.
        Some(worst.max(fitted.covered(&by[..new.len()], &by, MAX_SHIFT)?))
    }

    /// Taking vertex `x` out (nothing around it edited this round; on the outline, only when it is a
    /// corner of no more than a sliver, [`Tin::outline_corner`]) and filling its hole with the
    /// triangulation of its neighbours whose smallest angle is largest ([`best_triangulation`]):
    /// each triangle counter-clockwise in plan, with no edge under [`MIN_EDGE`] or already in the TIN, and
    /// within [`MAX_SHIFT`] of the fitted surface. `None` unless that smallest angle reaches 1° or exceeds
    /// both the star's and `floor`; else that angle and the edit.
    fn remove(&self, adj: &Adjacency, fitted: &Fitted, x: u32, touched: &[bool], floor: f64) -> Option<(f64, Change)> {
        let star = &adj.star[x as usize];
        let ring = self.link(star, x)?;
        let outline = if adj.boundary[x as usize] { Some(self.outline_corner(&ring, x)?) } else { None };
        if ring.iter().chain([&x]).any(|&i| touched[i as usize]) {
            return None;
        }
        let before = star.iter().filter_map(|&k| self.tris[k]).map(|t| self.angle(t)).fold(f64::INFINITY, f64::min);
        let n = ring.len();
        // The ring's own edges are in the TIN already; on the outline its last and first are not joined.
        let side = |a: u32, b: u32| {
            let (i, j) = (ring.iter().position(|&r| r == a), ring.iter().position(|&r| r == b));
            let joined = |i: usize, j: usize| j == i + 1 || (outline.is_none() && i == n - 1 && j == 0);
            matches!((i, j), (Some(i), Some(j)) if joined(i, j) || joined(j, i))
        };
        let score = |t: [u32; 3]| {
            let edges_ok = (0..3).all(|e| {
                let (p, q) = (t[e], t[(e + 1) % 3]);
                side(p, q) || (self.length(p, q) >= MIN_EDGE && !adj.edges.contains_key(&key(p, q)))
            });
            let near = || {
                let c = self.corners(t);
                fitted.vertical(c) <= MAX_SHIFT || fitted.shift(c, MAX_SHIFT).is_some()
            };
            (edges_ok && near()).then(|| self.angle(t))
        };
        let (after, new) = best_triangulation(&ring, |i| self.p(i), score)?;
        if !(after >= DISPLAY_MIN_ANGLE_DEG || (after > before && after > floor)) {
            return None;
        }
        let shift = self.shift(adj, fitted, star, &new)?;
        Some((after, Change { gone: star.clone(), new, shift, cut: outline }))
    }

    /// Vertex `x` on the outline with neighbours `ring` (first and last on the outline): the sliver of
    /// plan its removal takes off the outline, when `x` lies outside the chord from the last to the first
    /// and within [`Cut::bound`] of it; `None` otherwise.
    fn outline_corner(&self, ring: &[u32], x: u32) -> Option<Cut> {
        let (first, last) = (*ring.first()?, *ring.last()?);
        let length = self.plan_length(first, last);
        let cut = Cut { width: -self.plan_area2([last, first, x]) / length, length };
        (cut.width >= 0.0 && cut.width <= cut.bound()).then_some(cut)
    }

    /// The neighbours of vertex `x` in counter-clockwise order, from its star's triangles: a closed ring
    /// for an interior vertex, a fan from one outline neighbour to the other for one on the outline. `None`
    /// when they form neither (the outline passes through `x` more than once).
    fn link(&self, star: &[usize], x: u32) -> Option<Vec<u32>> {
        let mut next = BTreeMap::new();
        for &k in star {
            let t = self.tris[k]?;
            let e = t.iter().position(|&i| i == x)?;
            if next.insert(t[(e + 1) % 3], t[(e + 2) % 3]).is_some() {
                return None;
            }
        }
        let targets: BTreeSet<u32> = next.values().copied().collect();
        let start = next.keys().copied().find(|k| !targets.contains(k));
        let first = start.or_else(|| next.keys().next().copied())?;
        let mut ring = vec![first];
        while let Some(&n) = next.get(ring.last()?) {
            if n == first {
                break;
            }
            if ring.len() > next.len() {
                return None;
            }
            ring.push(n);
        }
        // Every triangle of the star used: a fan has one vertex more than it has triangles, a ring as many.
        (ring.len() == next.len() + usize::from(start.is_some())).then_some(ring)
    }

    /// Each sliver (smallest angle under [`DISPLAY_MIN_ANGLE_DEG`]), by the first of: a flip of one of its
    /// edges or the removal of one of its corners that leaves no sliver; on the outline, the cut
    /// ([`Tin::cut`]); the flip or removal that improves it most.
    fn fix_slivers(&mut self, adj: &Adjacency, fitted: &Fitted, touched: &mut [bool]) -> Edits {
        let mut edits = Edits::default();
        for k in 0..self.tris.len() {
            let Some(t) = self.tris[k] else { continue };
            let before = self.angle(t);
            if before >= DISPLAY_MIN_ANGLE_DEG || t.iter().any(|&i| touched[i as usize]) {
                continue;
            }
            let flips = (0..3).filter_map(|e| self.flip(adj, fitted, k, e, touched).map(|(a, c)| (a, c, false)));
            let removals =
                t.into_iter().filter_map(|x| self.remove(adj, fitted, x, touched, before).map(|(a, c)| (a, c, true)));
            let best = flips.chain(removals).max_by(|x, y| x.0.total_cmp(&y.0));
            let good = best.as_ref().is_some_and(|b| b.0 >= DISPLAY_MIN_ANGLE_DEG);
            match (best, if good { None } else { self.cut(adj, k) }) {
                (_, Some(change)) => {
                    edits.cut += 1;
                    self.apply(change, touched);
                }
                (Some((_, change, removal)), None) => {
                    if removal {
                        edits.removed += 1;
                    } else {
                        edits.flipped += 1;
                    }
                    self.apply(change, touched);
                }
                (None, None) => {}
            }
        }
        edits
    }

    /// Flipping edge `e` of triangle `k`: (a, b, c) and (b, a, d) become (c, a, d) and (d, b, c). `None`
    /// unless both are counter-clockwise in plan, the new edge is neither short nor in the TIN already,
    /// the smallest angle of the two grows, and the surface moves no more than [`MAX_SHIFT`]; else that
    /// angle and the edit.
    fn flip(&self, adj: &Adjacency, fitted: &Fitted, k: usize, e: usize, touched: &[bool]) -> Option<(f64, Change)> {
        let (a, b, c) = edge(self.tris[k]?, e);
        let other = adj.across(a, b, k)?;
        let o = self.tris[other]?;
        let d = o.iter().copied().find(|&i| i != a && i != b)?;
        if touched[d as usize] || adj.edges.contains_key(&key(c, d)) {
            return None;
        }
        let new = [[c, a, d], [d, b, c]];
        if new.iter().any(|&t| self.plan_area2(t) <= 0.0) || self.length(c, d) < MIN_EDGE {
            return None;
        }
        let before = self.angle([a, b, c]).min(self.angle(o));
        let after = self.angle(new[0]).min(self.angle(new[1]));
        if after <= before {
            return None;
        }
        let shift = self.shift(adj, fitted, &[k, other], &new)?;
        Some((after, Change { gone: vec![k, other], new: new.to_vec(), shift, cut: None }))
    }

    /// Cutting sliver `k` off the outline: when its longest edge in plan is on the outline and it is
    /// [`Tin::narrow`].
    fn cut(&self, adj: &Adjacency, k: usize) -> Option<Change> {
        let t = self.tris[k]?;
        let (a, b, _) = edge(t, self.longest(t));
        if !adj.on_outline(a, b) {
            return None;
        }
        let cut = self.narrow(t)?;
        Some(Change { gone: vec![k], new: Vec::new(), shift: 0.0, cut: Some(cut) })
    }

    /// The edge of `t` longest in plan.
    fn longest(&self, t: [u32; 3]) -> usize {
        let len = |e: usize| self.plan_length(t[e], t[(e + 1) % 3]);
        (0..3).fold(0, |best, e| if len(e) > len(best) { e } else { best })
    }

    /// The plan width and length of `t` (its apex's distance from its longest edge, that edge's length).
    fn plan_extent(&self, t: [u32; 3]) -> Cut {
        let (a, b, _) = edge(t, self.longest(t));
        let length = self.plan_length(a, b);
        Cut { width: self.plan_area2(t) / length.max(f64::MIN_POSITIVE), length }
    }

    /// `t`'s plan extent when it is narrow enough to be left out: no wider than sin 1° of its length (a
    /// sliver in plan) or than [`MIN_EDGE`] (see [`super::clean`]).
    fn narrow(&self, t: [u32; 3]) -> Option<Cut> {
        let cut = self.plan_extent(t);
        (cut.width <= cut.bound()).then_some(cut)
    }

    /// Leaves out the slivers and short-edged triangles no edit could fix, those that are narrow
    /// ([`Tin::narrow`]); returns how many.
    pub(super) fn leave_out(&mut self) -> usize {
        let mut n = 0;
        for k in 0..self.tris.len() {
            let Some(t) = self.tris[k] else { continue };
            let short = (0..3).any(|e| self.length(t[e], t[(e + 1) % 3]) < MIN_EDGE);
            if !(short || self.angle(t) < DISPLAY_MIN_ANGLE_DEG) {
                continue;
            }
            if let Some(cut) = self.narrow(t) {
                self.tris[k] = None;
                self.cuts.push(cut);
                n += 1;
            }
        }
        n
    }
}
