//! Which of the pairs a search finds are kept: those within their own cutoff when cutoffs
//! differ from pair to pair (`cutoffs.rs`), and the ghost rule (`ghosts.rs`). One sink applies
//! both, wrapped around every search and every Verlet build and filter, so every algorithm and
//! traversal follows the same rules.

use crate::cutoffs::{CutoffRule, SortedCutoffs};
use crate::options::Options;
use crate::output::ghosts::ghost_is_above;
use crate::search::{each_sorted_pair, owned_points, HitRows, PairSink, SpareRows};
use std::ops::ControlFlow;

/// The rules of one call: the ghost boundary the leaf loop also takes, `newton`, and the
/// cutoffs per pair if there are any.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PairRule<'c> {
    /// The ghost boundary, [`owned_points`].
    pub owned: u32,
    pub newton: bool,
    pub cutoffs: Option<&'c CutoffRule<'c>>,
    /// The cutoffs' per-point values in the order of the leaf set searched, if it gathered
    /// them: pairs from the leaf-pair search are then tested by their sorted slots.
    pub sorted: Option<&'c SortedCutoffs>,
}

impl<'c> PairRule<'c> {
    pub fn of(points: usize, options: &Options, cutoffs: Option<&'c CutoffRule<'c>>) -> Self {
        PairRule { owned: owned_points(points, options.ghosts), newton: options.newton, cutoffs, sorted: None }
    }

    /// The rule testing the pairs of a leaf search by the sorted slots of `sorted`.
    pub fn with_sorted(self, sorted: &'c SortedCutoffs) -> Self {
        PairRule { sorted: Some(sorted), ..self }
    }

    /// `inner` behind the rules.
    pub fn sink<S: PairSink>(self, inner: &mut S) -> RuleSink<'_, 'c, S> {
        RuleSink { rule: self, inner }
    }
}

/// Applies the rules to the pairs found and hands the rest on. Without ghosts every index is
/// below the boundary, and without cutoffs per pair there is nothing to test: each pair then
/// passes through two predictable branches.
pub(crate) struct RuleSink<'a, 'c, S> {
    rule: PairRule<'c>,
    inner: &'a mut S,
}

impl<S: PairSink> PairSink for RuleSink<'_, '_, S> {
    /// The cutoffs per pair test the squared distance, and the ghost rule orients by the vector.
    fn wants_geometry(&self) -> bool {
        self.rule.cutoffs.is_some() || self.rule.owned != u32::MAX || self.inner.wants_geometry()
    }

    #[inline(always)]
    fn pair(&mut self, i: u32, j: u32, shift: [i32; 3], r: [f64; 3], d2: f64) -> ControlFlow<()> {
        if let Some(cutoffs) = self.rule.cutoffs {
            if !cutoffs.keeps(i, j, d2) {
                return ControlFlow::Continue(());
            }
        }
        self.ghost_rule(i, j, shift, r, d2)
    }

    #[inline(always)]
    fn sorted_pair(
        &mut self,
        [si, sj]: [u32; 2],
        i: u32,
        j: u32,
        shift: [i32; 3],
        r: [f64; 3],
        d2: f64,
    ) -> ControlFlow<()> {
        let Some(sorted) = self.rule.sorted else {
            return self.pair(i, j, shift, r, d2);
        };
        let cutoffs = self.rule.cutoffs.expect("sorted cutoffs come with their rule");
        if !cutoffs.keeps_sorted(sorted, si, sj, d2) {
            return ControlFlow::Continue(());
        }
        self.ghost_rule(i, j, shift, r, d2)
    }

    /// Without cutoffs per pair and without ghosts every pair passes: the rows go on at once.
    #[inline(always)]
    fn sorted_rows(&mut self, si: u32, i: u32, rows: &HitRows) -> ControlFlow<()> {
        if self.rule.cutoffs.is_none() && self.rule.owned == u32::MAX {
            return self.inner.sorted_rows(si, i, rows);
        }
        each_sorted_pair(self, si, i, rows)
    }

    #[inline(always)]
    fn spare_rows(&mut self, rows: usize) -> Option<SpareRows> {
        if self.rule.cutoffs.is_none() && self.rule.owned == u32::MAX {
            return self.inner.spare_rows(rows);
        }
        None
    }

    #[inline(always)]
    fn added_rows(&mut self, rows: usize) {
        self.inner.added_rows(rows);
    }
}

impl<S: PairSink> RuleSink<'_, '_, S> {
    /// The ghost rule, then the inner sink.
    #[inline(always)]
    fn ghost_rule(&mut self, i: u32, j: u32, shift: [i32; 3], r: [f64; 3], d2: f64) -> ControlFlow<()> {
        let (i_owned, j_owned) = (i < self.rule.owned, j < self.rule.owned);
        if i_owned && j_owned {
            return self.inner.pair(i, j, shift, r, d2);
        }
        if !i_owned && !j_owned {
            return ControlFlow::Continue(());
        }
        // Ghost mode has no periodic axis: shifts are zero, so orienting is negating r.
        let (i, j, r) = if i_owned { (i, j, r) } else { (j, i, [-r[0], -r[1], -r[2]]) };
        if self.rule.newton && !ghost_is_above(r) {
            return ControlFlow::Continue(());
        }
        self.inner.pair(i, j, shift, r, d2)
    }
}
