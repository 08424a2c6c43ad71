//! The distance tests of one point against a block of up to 64 candidates, `LANES` at a time:
//! one AVX-512 register, two AVX2 registers, or portable code. Every path computes r = (x_j - x_i) (+ v) and then
//! (r_x^2 + r_y^2) + r_z^2 with the IEEE operations of [`pair_vector`](super::pair_vector) and
//! [`norm2`](super::norm2), which the compiler never fuses or reorders: the same bits, so the
//! same pairs and the same distances, on every CPU.
//!
//! The path is the best the CPU has, picked at run time ([`Simd::detect`]); `OCTOCELL_SIMD`
//! (`portable`, `avx2`, `avx512`) caps it, to compare paths or to rule one out.

use std::sync::atomic::{AtomicU8, Ordering::Relaxed};

/// Candidates per group of lanes (one AVX-512 register); a block holds whole groups.
pub(crate) const LANES: usize = 8;

/// The instruction set of the distance tests, in increasing order. Every one gives the same
/// list, bit for bit.
///
/// ```
/// use octocell::Simd;
/// let best = Simd::detect(); // what this CPU runs (under OCTOCELL_SIMD, if set)
/// assert_eq!(Simd::cap(Simd::Portable), Simd::Portable);
/// assert_eq!(Simd::cap(Simd::Avx512), best);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
#[repr(u8)]
#[non_exhaustive]
pub enum Simd {
    /// Plain Rust: eight scalar tests (which the compiler may still vectorise).
    Portable = 0,
    /// Two 4-lane AVX2 registers per test.
    Avx2 = 1,
    /// One 8-lane AVX-512 register per test.
    Avx512 = 2,
}

/// The cap set by `OCTOCELL_SIMD` or [`Simd::cap`]; `UNSET` until first read.
static CAP: AtomicU8 = AtomicU8::new(UNSET);
const UNSET: u8 = u8::MAX;

impl Simd {
    /// The best path this CPU runs, under the cap.
    pub fn detect() -> Simd {
        let best = best_available();
        let cap = match CAP.load(Relaxed) {
            UNSET => {
                let cap = match std::env::var("OCTOCELL_SIMD").as_deref() {
                    Ok("portable") => Simd::Portable,
                    Ok("avx2") => Simd::Avx2,
                    _ => Simd::Avx512,
                };
                CAP.store(cap as u8, Relaxed);
                cap
            }
            1 => Simd::Avx2,
            0 => Simd::Portable,
            _ => Simd::Avx512,
        };
        best.min(cap)
    }

    /// Caps the path of every later search in this process (as `OCTOCELL_SIMD` does), so that
    /// the paths can be compared; returns the path searches now take.
    pub fn cap(cap: Simd) -> Simd {
        CAP.store(cap as u8, Relaxed);
        Simd::detect()
    }
}

fn best_available() -> Simd {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::is_x86_feature_detected as has;
        // The bit instructions the search is compiled with on both paths (`search_leaves`).
        let bits = has!("bmi1") && has!("bmi2") && has!("lzcnt") && has!("popcnt");
        if bits && has!("avx512f") && has!("avx2") {
            return Simd::Avx512;
        }
        if bits && has!("avx2") {
            return Simd::Avx2;
        }
    }
    Simd::Portable
}

/// The limit of a distance test: one squared distance for every candidate, or per candidate
/// (rho_i + rho_j)^2 from the reach radius of the point and a column of the candidates'.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Limit<'a> {
    All(f64),
    Reach { rho_i: f64, rho: &'a [f64] },
}

/// The shift vectors added to the candidates' differences, (x_j - x_i) + v: none, one per
/// candidate (a column each), or one for all of them (a run seen through one periodic face).
#[derive(Debug, Clone, Copy)]
pub(crate) enum Shift<'a> {
    None,
    Columns([&'a [f64]; 3]),
    Same([f64; 3]),
}

/// Bit k set when candidate k of the columns `c` (whole groups of `LANES`, at most 64
/// candidates), seen from `xi` through the shift vectors `v`, is within `limit`.
/// Entries may be NaN: never within. One call per block of candidates, so that the point's
/// coordinates and the limit are broadcast once per block, not once per group of lanes.
#[inline(always)]
#[allow(unsafe_code)]
pub(crate) fn block_mask(simd: Simd, xi: [f64; 3], c: [&[f64]; 3], v: Shift, limit: Limit) -> u64 {
    let n = c[0].len();
    assert!(n.is_multiple_of(LANES) && n <= u64::BITS as usize, "whole groups of lanes, one bit each");
    assert!(c.iter().all(|col| col.len() == n), "columns of one length");
    if let Shift::Columns(v) = v {
        assert!(v.iter().all(|col| col.len() == n), "shift columns of the candidates' length");
    }
    if let Limit::Reach { rho, .. } = limit {
        assert_eq!(rho.len(), n, "a reach radius per candidate");
    }
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: `detect` returned this path only where the CPU has its features; the
        // columns hold n entries, checked above.
        match simd {
            Simd::Avx512 => return unsafe { x86::block_avx512(xi, c, v, limit) },
            Simd::Avx2 => return unsafe { x86::block_avx2(xi, c, v, limit) },
            Simd::Portable => {}
        }
    }
    let _ = simd;
    block_portable(xi, c, v, limit)
}

#[inline(always)]
fn block_portable(xi: [f64; 3], c: [&[f64]; 3], v: Shift, limit: Limit) -> u64 {
    let mut mask = 0;
    for k in 0..c[0].len() {
        let mut r = [c[0][k] - xi[0], c[1][k] - xi[1], c[2][k] - xi[2]];
        match v {
            Shift::None => {}
            Shift::Columns(v) => r = [r[0] + v[0][k], r[1] + v[1][k], r[2] + v[2][k]],
            Shift::Same(v) => r = [r[0] + v[0], r[1] + v[1], r[2] + v[2]],
        }
        let limit = match limit {
            Limit::All(l) => l,
            Limit::Reach { rho_i, rho } => (rho_i + rho[k]) * (rho_i + rho[k]),
        };
        mask |= ((super::norm2(r) <= limit) as u64) << k;
    }
    mask
}

#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
mod x86 {
    use super::{Limit, Shift, LANES};
    use std::arch::x86_64::*;

    /// Only where the CPU has AVX-512F, with columns of whole groups of `LANES` (at most 64
    /// entries, all of one length). Without a target feature of its own, so that it is inlined
    /// into the leaf loop compiled for AVX-512 (`search_leaves_avx512`), whose feature its
    /// intrinsics then take: a function of its own was called once per block, out of line.
    #[inline(always)]
    pub unsafe fn block_avx512(xi: [f64; 3], c: [&[f64]; 3], v: Shift, limit: Limit) -> u64 {
        let (bx, by, bz) = (_mm512_set1_pd(xi[0]), _mm512_set1_pd(xi[1]), _mm512_set1_pd(xi[2]));
        let (all, rho_i, rho) = match limit {
            Limit::All(l) => (_mm512_set1_pd(l), _mm512_setzero_pd(), None),
            Limit::Reach { rho_i, rho } => (_mm512_setzero_pd(), _mm512_set1_pd(rho_i), Some(rho)),
        };
        let mut mask = 0u64;
        for at in (0..c[0].len()).step_by(LANES) {
            // SAFETY: the caller's columns hold at + LANES entries.
            unsafe {
                let mut rx = _mm512_sub_pd(_mm512_loadu_pd(c[0].as_ptr().add(at)), bx);
                let mut ry = _mm512_sub_pd(_mm512_loadu_pd(c[1].as_ptr().add(at)), by);
                let mut rz = _mm512_sub_pd(_mm512_loadu_pd(c[2].as_ptr().add(at)), bz);
                match v {
                    Shift::None => {}
                    Shift::Columns(v) => {
                        rx = _mm512_add_pd(rx, _mm512_loadu_pd(v[0].as_ptr().add(at)));
                        ry = _mm512_add_pd(ry, _mm512_loadu_pd(v[1].as_ptr().add(at)));
                        rz = _mm512_add_pd(rz, _mm512_loadu_pd(v[2].as_ptr().add(at)));
                    }
                    Shift::Same(v) => {
                        rx = _mm512_add_pd(rx, _mm512_set1_pd(v[0]));
                        ry = _mm512_add_pd(ry, _mm512_set1_pd(v[1]));
                        rz = _mm512_add_pd(rz, _mm512_set1_pd(v[2]));
                    }
                }
                let d2 =
                    _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(rx, rx), _mm512_mul_pd(ry, ry)), _mm512_mul_pd(rz, rz));
                let limit = match rho {
                    None => all,
                    Some(rho) => {
                        let s = _mm512_add_pd(rho_i, _mm512_loadu_pd(rho.as_ptr().add(at)));
                        _mm512_mul_pd(s, s)
                    }
                };
                mask |= (_mm512_cmp_pd_mask::<_CMP_LE_OQ>(d2, limit) as u64) << at;
            }
        }
        mask
    }

    /// Only where the CPU has AVX2, with columns as for [`block_avx512`]: 4 lanes a register.
    /// Inlined into `search_leaves_avx2`, as [`block_avx512`] is.
    #[inline(always)]
    pub unsafe fn block_avx2(xi: [f64; 3], c: [&[f64]; 3], v: Shift, limit: Limit) -> u64 {
        let (bx, by, bz) = (_mm256_set1_pd(xi[0]), _mm256_set1_pd(xi[1]), _mm256_set1_pd(xi[2]));
        let (all, rho_i, rho) = match limit {
            Limit::All(l) => (_mm256_set1_pd(l), _mm256_setzero_pd(), None),
            Limit::Reach { rho_i, rho } => (_mm256_setzero_pd(), _mm256_set1_pd(rho_i), Some(rho)),
        };
        let mut mask = 0u64;
        for at in (0..c[0].len()).step_by(4) {
            // SAFETY: the caller's columns hold at + 4 entries (whole groups of LANES).
            unsafe {
                let mut rx = _mm256_sub_pd(_mm256_loadu_pd(c[0].as_ptr().add(at)), bx);
                let mut ry = _mm256_sub_pd(_mm256_loadu_pd(c[1].as_ptr().add(at)), by);
                let mut rz = _mm256_sub_pd(_mm256_loadu_pd(c[2].as_ptr().add(at)), bz);
                match v {
                    Shift::None => {}
                    Shift::Columns(v) => {
                        rx = _mm256_add_pd(rx, _mm256_loadu_pd(v[0].as_ptr().add(at)));
                        ry = _mm256_add_pd(ry, _mm256_loadu_pd(v[1].as_ptr().add(at)));
                        rz = _mm256_add_pd(rz, _mm256_loadu_pd(v[2].as_ptr().add(at)));
                    }
                    Shift::Same(v) => {
                        rx = _mm256_add_pd(rx, _mm256_set1_pd(v[0]));
                        ry = _mm256_add_pd(ry, _mm256_set1_pd(v[1]));
                        rz = _mm256_add_pd(rz, _mm256_set1_pd(v[2]));
                    }
                }
                let d2 =
                    _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(rx, rx), _mm256_mul_pd(ry, ry)), _mm256_mul_pd(rz, rz));
                let limit = match rho {
                    None => all,
                    Some(rho) => {
                        let s = _mm256_add_pd(rho_i, _mm256_loadu_pd(rho.as_ptr().add(at)));
                        _mm256_mul_pd(s, s)
                    }
                };
                mask |= (_mm256_movemask_pd(_mm256_cmp_pd::<_CMP_LE_OQ>(d2, limit)) as u64) << at;
            }
        }
        mask
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Random blocks of 8 to 64 candidates with values near the limit, NaN entries, and shift
    /// vectors: every path the CPU has gives the portable path's mask, and the portable mask is
    /// the scalar test of each candidate.
    #[test]
    fn every_path_gives_the_portable_mask() {
        let mut random = crate::test_random::unit_random(99);
        let paths: Vec<Simd> =
            [Simd::Portable, Simd::Avx2, Simd::Avx512].into_iter().filter(|&s| s <= best_available()).collect();
        for round in 0..20000 {
            let n = LANES * (1 + round % 8);
            let xi = [random() * 3.0, random() * 3.0, random() * 3.0];
            let mut cols = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
            let mut shifts = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
            for k in 0..n {
                for a in 0..3 {
                    cols[a][k] = xi[a] + (random() - 0.5) * 2.0;
                    shifts[a][k] = (random() - 0.5) * 0.1;
                }
                if round % 7 == 0 && k % 8 == 3 {
                    cols[1][k] = f64::NAN;
                }
            }
            // A limit equal to one candidate's squared distance: the inclusive edge.
            let edge = n - 6;
            let r = [cols[0][edge] - xi[0], cols[1][edge] - xi[1], cols[2][edge] - xi[2]];
            let limit = if round % 2 == 0 { crate::search::norm2(r) } else { 0.5 };
            let c = [&cols[0][..], &cols[1][..], &cols[2][..]];
            let v = [&shifts[0][..], &shifts[1][..], &shifts[2][..]];
            let rho: Vec<f64> = (0..n).map(|_| random()).collect();
            let rho_i = random();
            let same = [shifts[0][0], shifts[1][0], shifts[2][0]];
            for shifted in [Shift::None, Shift::Columns(v), Shift::Same(same)] {
                let want = block_mask(Simd::Portable, xi, c, shifted, Limit::All(limit));
                let reach = Limit::Reach { rho_i, rho: &rho };
                let want_reach = block_mask(Simd::Portable, xi, c, shifted, reach);
                for k in 0..n {
                    let mut r = [cols[0][k] - xi[0], cols[1][k] - xi[1], cols[2][k] - xi[2]];
                    match shifted {
                        Shift::None => {}
                        Shift::Columns(v) => r = [r[0] + v[0][k], r[1] + v[1][k], r[2] + v[2][k]],
                        Shift::Same(v) => r = [r[0] + v[0], r[1] + v[1], r[2] + v[2]],
                    }
                    let d2 = crate::search::norm2(r);
                    assert_eq!(want >> k & 1 == 1, d2 <= limit, "candidate {k} of {n}");
                    let within = d2 <= (rho_i + rho[k]) * (rho_i + rho[k]);
                    assert_eq!(want_reach >> k & 1 == 1, within, "candidate {k} of {n}, reach limit");
                }
                assert_eq!(want.checked_shr(n as u32).unwrap_or(0), 0, "no bit beyond the block");
                for &path in &paths {
                    assert_eq!(block_mask(path, xi, c, shifted, Limit::All(limit)), want, "{path:?} round {round}");
                    assert_eq!(block_mask(path, xi, c, shifted, reach), want_reach, "{path:?} reach, round {round}");
                }
                if round % 2 == 0 && matches!(shifted, Shift::None) {
                    assert_ne!(want & 1 << edge, 0, "the candidate at the limit passes");
                }
            }
        }
    }
}
