//! Disjoint sets (union–find): small-cluster removal joins cubes of points, registration joins the
//! target detections of different stations, inspection joins the cells of out-of-tolerance clusters.

/// Disjoint sets with path halving and union by lower root, so roots do not depend on the order of joins
/// within a component's history and results stay deterministic.
pub(crate) struct Sets(Vec<u32>);

impl Sets {
    /// `n` singletons.
    pub(crate) fn new(n: usize) -> Sets {
        Sets((0..n as u32).collect())
    }

    pub(crate) fn root(&mut self, mut i: u32) -> u32 {
        while self.0[i as usize] != i {
            let up = self.0[self.0[i as usize] as usize];
            self.0[i as usize] = up;
            i = up;
        }
        i
    }

    pub(crate) fn join(&mut self, a: u32, b: u32) {
        let (a, b) = (self.root(a), self.root(b));
        if a != b {
            self.0[a.max(b) as usize] = a.min(b);
        }
    }
}
