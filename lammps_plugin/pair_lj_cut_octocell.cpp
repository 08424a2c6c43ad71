// pair_style lj/cut/octocell: see pair_lj_cut_octocell.h. The physics is lj/cut's, term for term.
#include "pair_lj_cut_octocell.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "force.h"
#include "memory.h"
#include "neighbor.h"
#include "update.h"
#include "utils.h"

#include <cmath>
#include <mpi.h>

using namespace LAMMPS_NS;

namespace {
constexpr double PI = 3.14159265358979323846;
// octocell searches at the largest cutoff + skin, inclusive and widened by this relative
// margin, so that every pair LAMMPS's strict test rsq < cutsq[itype][jtype] would keep is among
// its candidates whatever the rounding; that test then selects them exactly as lj/cut does.
constexpr double SEARCH_MARGIN = 1e-12;
}  // namespace

PairLJCutOctocell::PairLJCutOctocell(LAMMPS *lmp) : Pair(lmp), list{}, searched_at(-1) {
  single_enable = 1;
  respa_enable = 0;
  writedata = 0;
  restartinfo = 0;
  options = octocell_options_default(1.0);
}

PairLJCutOctocell::~PairLJCutOctocell() {
  octocell_neighbor_list_free(&list);
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(cutsq);
    memory->destroy(cut);
    memory->destroy(epsilon);
    memory->destroy(sigma);
    memory->destroy(lj1);
    memory->destroy(lj2);
    memory->destroy(lj3);
    memory->destroy(lj4);
    memory->destroy(offset);
  }
}

void PairLJCutOctocell::allocate() {
  allocated = 1;
  const int n = atom->ntypes + 1;
  memory->create(setflag, n, n, "pair:setflag");
  for (int i = 1; i < n; i++)
    for (int j = i; j < n; j++) setflag[i][j] = 0;
  memory->create(cutsq, n, n, "pair:cutsq");
  memory->create(cut, n, n, "pair:cut");
  memory->create(epsilon, n, n, "pair:epsilon");
  memory->create(sigma, n, n, "pair:sigma");
  memory->create(lj1, n, n, "pair:lj1");
  memory->create(lj2, n, n, "pair:lj2");
  memory->create(lj3, n, n, "pair:lj3");
  memory->create(lj4, n, n, "pair:lj4");
  memory->create(offset, n, n, "pair:offset");
}

// pair_style lj/cut/octocell cutoff
void PairLJCutOctocell::settings(int narg, char **arg) {
  if (narg != 1) error->all(FLERR, "Illegal pair_style lj/cut/octocell command: expected one global cutoff");
  cut_global = utils::numeric(FLERR, arg[0], false, lmp);
  if (allocated) {
    for (int i = 1; i <= atom->ntypes; i++)
      for (int j = i; j <= atom->ntypes; j++)
        if (setflag[i][j]) cut[i][j] = cut_global;
  }
}

// pair_coeff I J epsilon sigma [cutoff]
void PairLJCutOctocell::coeff(int narg, char **arg) {
  if (narg < 4 || narg > 5) error->all(FLERR, "Incorrect args for pair coefficients");
  if (!allocated) allocate();
  int ilo, ihi, jlo, jhi;
  utils::bounds(FLERR, arg[0], 1, atom->ntypes, ilo, ihi, error);
  utils::bounds(FLERR, arg[1], 1, atom->ntypes, jlo, jhi, error);
  const double epsilon_one = utils::numeric(FLERR, arg[2], false, lmp);
  const double sigma_one = utils::numeric(FLERR, arg[3], false, lmp);
  const double cut_one = narg == 5 ? utils::numeric(FLERR, arg[4], false, lmp) : cut_global;
  int count = 0;
  for (int i = ilo; i <= ihi; i++) {
    for (int j = (jlo > i ? jlo : i); j <= jhi; j++) {
      epsilon[i][j] = epsilon_one;
      sigma[i][j] = sigma_one;
      cut[i][j] = cut_one;
      setflag[i][j] = 1;
      count++;
    }
  }
  if (count == 0) error->all(FLERR, "Incorrect args for pair coefficients");
}

// No neighbour request: LAMMPS builds no list (and bins nothing) for this style.
void PairLJCutOctocell::init_style() {
  if (atom->molecular != Atom::ATOMIC)
    error->all(FLERR, "pair_style lj/cut/octocell needs an atomic system: its pairs carry no special-bond factors");
  options = octocell_options_default(1.0);
  options.inclusive = true;
  options.return_shifts = false;
  options.n_threads = 1;  // one thread per MPI rank
  searched_at = -1;
}

double PairLJCutOctocell::init_one(int i, int j) {
  if (setflag[i][j] == 0) {
    epsilon[i][j] = mix_energy(epsilon[i][i], epsilon[j][j], sigma[i][i], sigma[j][j]);
    sigma[i][j] = mix_distance(sigma[i][i], sigma[j][j]);
    cut[i][j] = mix_distance(cut[i][i], cut[j][j]);
  }
  lj1[i][j] = 48.0 * epsilon[i][j] * std::pow(sigma[i][j], 12.0);
  lj2[i][j] = 24.0 * epsilon[i][j] * std::pow(sigma[i][j], 6.0);
  lj3[i][j] = 4.0 * epsilon[i][j] * std::pow(sigma[i][j], 12.0);
  lj4[i][j] = 4.0 * epsilon[i][j] * std::pow(sigma[i][j], 6.0);
  if (offset_flag && (cut[i][j] > 0.0)) {
    const double ratio = sigma[i][j] / cut[i][j];
    offset[i][j] = 4.0 * epsilon[i][j] * (std::pow(ratio, 12.0) - std::pow(ratio, 6.0));
  } else {
    offset[i][j] = 0.0;
  }
  lj1[j][i] = lj1[i][j];
  lj2[j][i] = lj2[i][j];
  lj3[j][i] = lj3[i][j];
  lj4[j][i] = lj4[i][j];
  offset[j][i] = offset[i][j];

  // Long-range tail correction, as lj/cut: counts of the two types over all ranks.
  if (tail_flag) {
    const int *type = atom->type;
    double count[2] = {0.0, 0.0}, all[2];
    for (int k = 0; k < atom->nlocal; k++) {
      if (type[k] == i) count[0] += 1.0;
      if (type[k] == j) count[1] += 1.0;
    }
    MPI_Allreduce(count, all, 2, MPI_DOUBLE, MPI_SUM, world);
    const double sig2 = sigma[i][j] * sigma[i][j];
    const double sig6 = sig2 * sig2 * sig2;
    const double rc3 = cut[i][j] * cut[i][j] * cut[i][j];
    const double rc6 = rc3 * rc3;
    const double rc9 = rc3 * rc6;
    const double prefactor = 8.0 * PI * all[0] * all[1] * epsilon[i][j] * sig6 / (9.0 * rc9);
    etail_ij = prefactor * (sig6 - 3.0 * rc6);
    ptail_ij = 2.0 * prefactor * (2.0 * sig6 - 3.0 * rc6);
  }
  return cut[i][j];
}

// The candidate pairs: owned-owned and owned-ghost pairs within cutforce + skin, searched
// afresh each time LAMMPS reneighbours and kept until it does again, as LAMMPS keeps its own
// list (between reneighbourings atoms keep their indices and ghosts their owners).
void PairLJCutOctocell::find_pairs() {
  if (neighbor->ncalls == searched_at) return;
  const int nall = atom->nlocal + atom->nghost;
  options.cutoff = (cutforce + neighbor->skin) * (1.0 + SEARCH_MARGIN);
  options.ghosts = static_cast<size_t>(atom->nghost);
  options.newton = force->newton_pair != 0;
  const double *x = nall > 0 ? atom->x[0] : nullptr;
  const octocell_status status = octocell_neighbors(x, static_cast<size_t>(nall), nullptr, nullptr, &options, &list);
  if (status != OCTOCELL_OK)
    error->one(FLERR, "pair_style lj/cut/octocell: octocell {}: {}", octocell_status_name(status), octocell_last_error());
  // Grouped by i (a counting sort): owned-ghost pairs come as (owned, ghost), so every i is owned.
  const int nlocal = atom->nlocal;
  first.assign(static_cast<std::size_t>(nlocal) + 1, 0);
  const uint32_t *pairs = list.pairs;
  for (size_t p = 0; p < list.length; p++) first[pairs[2 * p] + 1]++;
  for (int i = 0; i < nlocal; i++) first[i + 1] += first[i];
  neighbours.resize(list.length);
  std::vector<std::size_t> next(first.begin(), first.end() - 1);
  neighbour_types.resize(list.length);
  const int *type = atom->type;
  for (size_t p = 0; p < list.length; p++) {
    const std::size_t slot = next[pairs[2 * p]]++;
    neighbours[slot] = pairs[2 * p + 1];
    neighbour_types[slot] = type[pairs[2 * p + 1]];  // types change only where LAMMPS reneighbours
  }
  // The rows hold the candidates now: octocell's arrays are given back until the next search.
  octocell_neighbor_list_free(&list);
  searched_at = neighbor->ncalls;
}

namespace {
// The candidates of one owned atom i: r = x_i - x_j and the force factor fpair, 0 beyond the
// cutoff of the pair's types (branch-free: a third of the candidates lie beyond it). One plain
// loop without a reduction, which the compiler vectorises with gathers; built for AVX-512, AVX2
// and plain x86-64 and picked at run time (target_clones). Without floating-point contraction
// (-ffp-contract=off) every build gives the same bits.
__attribute__((target_clones("avx512f", "avx2", "default"))) void row_forces(
    const double *__restrict__ x, const int *__restrict__ types, const std::uint32_t *__restrict__ neighbours,
    std::size_t count, const double *__restrict__ xi,
    const double *__restrict__ cutsqi, const double *__restrict__ lj1i, const double *__restrict__ lj2i,
    double *__restrict__ dx, double *__restrict__ dy, double *__restrict__ dz, double *__restrict__ fpair) {
  const double x0 = xi[0], y0 = xi[1], z0 = xi[2];
  for (std::size_t n = 0; n < count; n++) {
    const std::uint32_t j = neighbours[n];
    const double ex = x0 - x[3 * j];
    const double ey = y0 - x[3 * j + 1];
    const double ez = z0 - x[3 * j + 2];
    const double rsq = ex * ex + ey * ey + ez * ez;
    const int jtype = types[n];
    const double r2inv = 1.0 / rsq;
    const double r6inv = r2inv * r2inv * r2inv;
    const double f = r6inv * (lj1i[jtype] * r6inv - lj2i[jtype]) * r2inv;
    dx[n] = ex;
    dy[n] = ey;
    dz[n] = ez;
    fpair[n] = rsq < cutsqi[jtype] ? f : 0.0;
  }
}
}  // namespace

void PairLJCutOctocell::compute(int eflag, int vflag) {
  ev_init(eflag, vflag);
  find_pairs();
  double **x = atom->x;
  double **f = atom->f;
  const int *type = atom->type;
  const int nlocal = atom->nlocal;
  const int newton_pair = force->newton_pair;
  const double *xx = nlocal > 0 ? x[0] : nullptr;  // LAMMPS's x is one contiguous array
  for (int i = 0; i < nlocal; i++) {
    const std::size_t count = first[i + 1] - first[i];
    const std::uint32_t *row = neighbours.data() + first[i];
    if (fpair.size() < count) {
      del.resize(3 * count);
      fpair.resize(count);
    }
    double *dx = del.data(), *dy = dx + count, *dz = dy + count;
    const int itype = type[i];
    row_forces(xx, neighbour_types.data() + first[i], row, count, x[i], cutsq[itype], lj1[itype], lj2[itype], dx, dy, dz, fpair.data());
    double fx = 0.0, fy = 0.0, fz = 0.0;
    for (std::size_t n = 0; n < count; n++) {
      const int j = static_cast<int>(row[n]);
      fx += dx[n] * fpair[n];
      fy += dy[n] * fpair[n];
      fz += dz[n] * fpair[n];
      if (newton_pair || j < nlocal) {  // predictable: ghosts sort after the owned atoms
        f[j][0] -= dx[n] * fpair[n];
        f[j][1] -= dy[n] * fpair[n];
        f[j][2] -= dz[n] * fpair[n];
      }
    }
    f[i][0] += fx;
    f[i][1] += fy;
    f[i][2] += fz;
    if (!evflag) continue;
    // Energy and virial steps: lj/cut's tallies, for the pairs within the cutoff.
    for (std::size_t n = 0; n < count; n++) {
      const int j = static_cast<int>(row[n]);
      const int jtype = type[j];
      const double rsq = dx[n] * dx[n] + dy[n] * dy[n] + dz[n] * dz[n];
      if (!(rsq < cutsq[itype][jtype])) continue;
      double evdwl = 0.0;
      if (eflag) {
        const double r2inv = 1.0 / rsq;
        const double r6inv = r2inv * r2inv * r2inv;
        evdwl = r6inv * (lj3[itype][jtype] * r6inv - lj4[itype][jtype]) - offset[itype][jtype];
      }
      ev_tally(i, j, nlocal, newton_pair, evdwl, 0.0, fpair[n], dx[n], dy[n], dz[n]);
    }
  }
  if (vflag_fdotr) virial_fdotr_compute();
}

double PairLJCutOctocell::single(int, int, int itype, int jtype, double rsq, double, double factor_lj,
                                 double &fforce) {
  const double r2inv = 1.0 / rsq;
  const double r6inv = r2inv * r2inv * r2inv;
  const double forcelj = r6inv * (lj1[itype][jtype] * r6inv - lj2[itype][jtype]);
  fforce = factor_lj * forcelj * r2inv;
  const double philj = r6inv * (lj3[itype][jtype] * r6inv - lj4[itype][jtype]) - offset[itype][jtype];
  return factor_lj * philj;
}

// Reported in LAMMPS's per-rank memory: the candidate rows and their buffers, which stay
// between reneighbourings. octocell's search and pair array, held only while the rows are
// built, are not counted (LAMMPS does not count its transient build buffers either).
double PairLJCutOctocell::memory_usage() {
  double bytes = Pair::memory_usage();
  const int n = atom->ntypes + 1;
  bytes += 9.0 * n * n * sizeof(double);
  bytes += sizeof(std::size_t) * first.capacity() + sizeof(std::uint32_t) * neighbours.capacity();
  bytes += sizeof(int) * neighbour_types.capacity() + sizeof(double) * (del.capacity() + fpair.capacity());
  return bytes;
}
