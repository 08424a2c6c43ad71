// LAMMPS with octocell as its neighbour list, through `fix external` (pf/callback).
//
// A Lennard-Jones liquid (FCC lattice at density 0.8442 with every atom displaced by up to 0.1,
// T = 1.44, cutoff 2.5, LJ units) runs
// in LAMMPS on any number of MPI ranks. Each step the callback hands LAMMPS's owned and ghost
// atoms to octocell in ghost mode (open box: LAMMPS supplies the periodic images as ghosts),
// keeps octocell's Verlet list between steps (skin 0.3) and returns the LJ forces on the owned
// atoms, the energy and the virial. LAMMPS does everything else: decomposition, ghost
// exchange, integration.
//
//   lammps_octocell check  [--cells 10] [--steps 1000] [--newton on|off]
//       LAMMPS's own `pair_style lj/cut` drives the dynamics; at every step the callback
//       computes octocell's forces on the same positions and compares them with LAMMPS's;
//       with newton off it compares each rank's pairs with LAMMPS's own neighbour list
//       (lammps_find_pair_neighlist, filtered at the cutoff); with either setting it gathers
//       octocell's newton-on lists of all ranks and compares their union with a serial
//       octocell list of the whole periodic box: each pair exactly once.
//   lammps_octocell energy [--cells 10] [--steps 1000]
//       the same start run twice, by lj/cut and by octocell through fix external: the
//       potential energy and pressure of each step compared.
//   lammps_octocell time   [--cells 20] [--steps 1000]
//       time per step of lj/cut (newton on and off) and of octocell, run in turn over three
//       rounds (the fastest of each reported), with the callback's cost split out.
//
// Fix external returns forces for owned atoms only, so the force runs use `newton off`: each
// rank computes every pair that crosses its boundary, counting half its energy and virial.
// Exit status 1 when a check fails.
#include <lammps/library.h>
#include <mpi.h>
#include <octocell.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

namespace {

constexpr double cutoff = 2.5;
constexpr double skin = 0.3;
// LAMMPS keeps special-bond bits in the top of neighbour indices.
constexpr int neighbor_mask = 0x3FFFFFFF;

struct Settings {
    std::string mode;
    int cells = 10;
    int steps = 1000;
    bool newton = false;
};

// What the callback needs and what it measured.
struct Context {
    void *lmp = nullptr;
    bool check = false;  // compare with LAMMPS's lj/cut instead of applying forces
    octocell_options options{};
    octocell_neighbor_list list{};         // newton off: the forces
    octocell_neighbor_list newton_list{};  // newton on: the union check
    octocell_neighbor_list serial{};       // rank 0: the whole box
    std::vector<double> force;             // owned atoms, 3 each
    // Timing (seconds, this rank).
    double search_seconds = 0, force_seconds = 0;
    long calls = 0;
    // Checks (this rank; reduced at the end).
    double largest_relative_force = 0;  // max over atoms of |f_octocell - f_lammps| / |f_lammps|
    double largest_scaled_force = 0;    // max of |f_octocell - f_lammps| / rms |f_lammps|
    long list_mismatches = 0, lammps_pairs = 0;
    long union_mismatches = 0, union_pairs = 0, serial_pairs = 0;
};

void fail_if(bool bad, const char *what) {
    if (bad) {
        std::fprintf(stderr, "lammps_octocell: %s\n", what);
        MPI_Abort(MPI_COMM_WORLD, 2);
    }
}

void neighbors(const double *x, std::size_t n, const double *box, const bool *periodic, const octocell_options &o,
               octocell_neighbor_list &list) {
    octocell_status status = octocell_neighbors(x, n, box, periodic, &o, &list);
    if (status != OCTOCELL_OK) {
        std::fprintf(stderr, "octocell: %s: %s\n", octocell_status_name(status), octocell_last_error());
        MPI_Abort(MPI_COMM_WORLD, 2);
    }
}

int nghost(void *lmp) { return *static_cast<int *>(lammps_extract_global(lmp, "nghost")); }

// LJ force factor F/r (times r = x_i - x_j gives the force on i) and energy at r^2, as
// LAMMPS's lj/cut computes them (epsilon = sigma = 1, no shift).
inline void lennard_jones(double r2, double &fpair, double &energy) {
    const double r2inv = 1.0 / r2, r6inv = r2inv * r2inv * r2inv;
    fpair = r6inv * (48.0 * r6inv - 24.0) * r2inv;
    energy = r6inv * (4.0 * r6inv - 4.0);
}

// Forces on the owned atoms, energy and virial of this rank (newton off: owned-ghost pairs
// count half). The pairs come from octocell's Verlet list over owned and ghost atoms.
void lj_forces(Context &c, int nlocal, double **x, double &energy, double virial[6]) {
    const std::size_t n = nlocal + nghost(c.lmp);
    c.options.ghosts = n - nlocal;
    c.options.newton = false;
    double t0 = MPI_Wtime();
    neighbors(x[0], n, nullptr, nullptr, c.options, c.list);
    double t1 = MPI_Wtime();
    c.force.assign(3 * nlocal, 0.0);
    energy = 0;
    std::fill(virial, virial + 6, 0.0);
    double *f = c.force.data();
    for (std::size_t p = 0; p < c.list.length; p++) {
        const std::uint32_t i = c.list.pairs[2 * p], j = c.list.pairs[2 * p + 1];  // i is owned
        // x_i - x_j as LAMMPS takes it (ghost mode has no shifts): only the pairs were asked for,
        // which moves 8 bytes per pair through memory instead of 32 with the vectors.
        const double del[3] = {x[i][0] - x[j][0], x[i][1] - x[j][1], x[i][2] - x[j][2]};
        double fpair, e;
        lennard_jones(del[0] * del[0] + del[1] * del[1] + del[2] * del[2], fpair, e);
        const double share = j < std::uint32_t(nlocal) ? 1.0 : 0.5;
        for (int k = 0; k < 3; k++) f[3 * i + k] += del[k] * fpair;
        if (share == 1.0)
            for (int k = 0; k < 3; k++) f[3 * j + k] -= del[k] * fpair;
        energy += share * e;
        const double v[6] = {del[0] * del[0], del[1] * del[1], del[2] * del[2],
                             del[0] * del[1], del[0] * del[2], del[1] * del[2]};
        for (int k = 0; k < 6; k++) virial[k] += share * v[k] * fpair;
    }
    c.search_seconds += t1 - t0;
    c.force_seconds += MPI_Wtime() - t1;
    c.calls++;
}

// (i, j) with i owned; an owned-owned pair as (smaller, larger).
std::pair<int, int> oriented(int i, int j, int nlocal) {
    if (j < nlocal && j < i) return {j, i};
    return {i, j};
}

// This rank's pairs within the cutoff: octocell's newton-off list against LAMMPS's list.
void compare_with_lammps_list(Context &c, int nlocal, double **x) {
    int index = lammps_find_pair_neighlist(c.lmp, "lj/cut", 1, 0, 0);
    fail_if(index < 0, "no lj/cut neighbour list");
    std::vector<std::pair<int, int>> theirs, ours;
    for (int e = 0, count = lammps_neighlist_num_elements(c.lmp, index); e < count; e++) {
        int i, numneigh, *neigh;
        lammps_neighlist_element_neighbors(c.lmp, index, e, &i, &numneigh, &neigh);
        for (int k = 0; k < numneigh; k++) {
            const int j = neigh[k] & neighbor_mask;
            const double dx = x[i][0] - x[j][0], dy = x[i][1] - x[j][1], dz = x[i][2] - x[j][2];
            if (dx * dx + dy * dy + dz * dz < cutoff * cutoff) theirs.push_back(oriented(i, j, nlocal));
        }
    }
    for (std::size_t p = 0; p < c.list.length; p++)
        ours.push_back(oriented(c.list.pairs[2 * p], c.list.pairs[2 * p + 1], nlocal));
    std::sort(theirs.begin(), theirs.end());
    std::sort(ours.begin(), ours.end());
    std::vector<std::pair<int, int>> differ;
    std::set_symmetric_difference(theirs.begin(), theirs.end(), ours.begin(), ours.end(), std::back_inserter(differ));
    c.list_mismatches += differ.size();
    c.lammps_pairs += theirs.size();
}

// The union over ranks of octocell's newton-on lists, against a serial octocell list of the
// whole periodic box (built on rank 0 from the gathered positions), pairs named by atom tags.
void compare_union_with_serial(Context &c, int nlocal, int *tag, double **x) {
    int rank, ranks;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &ranks);
    const std::size_t n = nlocal + nghost(c.lmp);
    octocell_options o = c.options;
    o.ghosts = n - nlocal;
    o.newton = true;
    neighbors(x[0], n, nullptr, nullptr, o, c.newton_list);
    std::vector<std::int64_t> mine;
    for (std::size_t p = 0; p < c.newton_list.length; p++) {
        std::int64_t a = tag[c.newton_list.pairs[2 * p]], b = tag[c.newton_list.pairs[2 * p + 1]];
        mine.push_back(std::min(a, b) << 32 | std::max(a, b));
    }
    int count = mine.size();
    std::vector<int> counts(ranks), offsets(ranks);
    MPI_Gather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
    std::vector<std::int64_t> all;
    if (rank == 0) {
        for (int r = 1; r < ranks; r++) offsets[r] = offsets[r - 1] + counts[r - 1];
        all.resize(offsets[ranks - 1] + counts[ranks - 1]);
    }
    MPI_Gatherv(mine.data(), count, MPI_INT64_T, all.data(), counts.data(), offsets.data(), MPI_INT64_T, 0,
                MPI_COMM_WORLD);
    const int natoms = static_cast<int>(lammps_get_natoms(c.lmp));
    std::vector<double> everything(3 * natoms);
    lammps_gather_atoms(c.lmp, const_cast<char *>("x"), 1, 3, everything.data());  // by tag, collective
    if (rank != 0) return;
    double lo[3], hi[3], xy, yz, xz;
    int periodicity[3], box_change;
    lammps_extract_box(c.lmp, lo, hi, &xy, &yz, &xz, periodicity, &box_change);
    const double box[9] = {hi[0] - lo[0], 0, 0, xy, hi[1] - lo[1], 0, xz, yz, hi[2] - lo[2]};
    const bool periodic[3] = {true, true, true};
    octocell_options serial = octocell_options_default(cutoff);
    serial.n_threads = 1;
    neighbors(everything.data(), natoms, box, periodic, serial, c.serial);
    std::vector<std::int64_t> want;
    for (std::size_t p = 0; p < c.serial.length; p++) {
        std::int64_t a = c.serial.pairs[2 * p] + 1, b = c.serial.pairs[2 * p + 1] + 1;  // tags are 1-based
        want.push_back(std::min(a, b) << 32 | std::max(a, b));
    }
    std::sort(all.begin(), all.end());
    std::sort(want.begin(), want.end());
    std::vector<std::int64_t> differ;
    std::set_symmetric_difference(all.begin(), all.end(), want.begin(), want.end(), std::back_inserter(differ));
    c.union_mismatches += differ.size();
    c.union_pairs += all.size();
    c.serial_pairs += want.size();
}

void callback(void *ptr, std::int64_t /*step*/, int nlocal, int *tag, double **x, double **fext) {
    Context &c = *static_cast<Context *>(ptr);
    double energy, virial[6];
    lj_forces(c, nlocal, x, energy, virial);
    if (!c.check) {
        for (int i = 0; i < nlocal; i++)
            for (int k = 0; k < 3; k++) fext[i][k] = c.force[3 * i + k];
        double total[7], local[7] = {energy, virial[0], virial[1], virial[2], virial[3], virial[4], virial[5]};
        MPI_Allreduce(local, total, 7, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
        lammps_fix_external_set_energy_global(c.lmp, "octocell", total[0]);
        lammps_fix_external_set_virial_global(c.lmp, "octocell", total + 1);
        return;
    }
    // Check mode: LAMMPS's lj/cut forces are complete in atom->f (post_force runs after the
    // reverse communication); octocell's are compared and not applied.
    double **f = static_cast<double **>(lammps_extract_atom(c.lmp, "f"));
    double squares = 0;
    for (int i = 0; i < nlocal; i++) {
        for (int k = 0; k < 3; k++) fext[i][k] = 0.0;
        squares += f[i][0] * f[i][0] + f[i][1] * f[i][1] + f[i][2] * f[i][2];
    }
    double sums[2] = {squares, double(nlocal)}, total[2];
    MPI_Allreduce(sums, total, 2, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
    const double rms = std::sqrt(total[0] / total[1]);
    for (int i = 0; i < nlocal; i++) {
        double d2 = 0, f2 = 0;
        for (int k = 0; k < 3; k++) {
            const double d = c.force[3 * i + k] - f[i][k];
            d2 += d * d;
            f2 += f[i][k] * f[i][k];
        }
        c.largest_relative_force = std::max(c.largest_relative_force, std::sqrt(d2 / f2));
        c.largest_scaled_force = std::max(c.largest_scaled_force, std::sqrt(d2) / rms);
    }
    if (lammps_extract_setting(c.lmp, "newton_pair") == 0) compare_with_lammps_list(c, nlocal, x);
    compare_union_with_serial(c, nlocal, tag, x);
}

enum class Forces { native, octocell, both };

// A LAMMPS instance with the LJ liquid, its forces from lj/cut, from octocell, or both (check).
void *open_lammps(const Settings &s, Forces forces, bool newton, Context &c) {
    const char *args[] = {"lammps", "-log", "none", "-screen", "none", "-nocite"};
    void *lmp = lammps_open(6, const_cast<char **>(args), MPI_COMM_WORLD, nullptr);
    fail_if(lmp == nullptr, "LAMMPS did not start");
    const std::string cells = std::to_string(s.cells);
    std::vector<std::string> commands = {
        "units lj",
        "atom_style atomic",
        "atom_modify map array",
        std::string("newton ") + (newton ? "on" : "off"),
        "lattice fcc 0.8442",
        "region box block 0 " + cells + " 0 " + cells + " 0 " + cells,
        "create_box 1 box",
        "create_atoms 1 box",
        // Off the lattice sites, where every force would vanish by symmetry.
        "displace_atoms all random 0.1 0.1 0.1 4711 units box",
        "mass 1 1.0",
        "velocity all create 1.44 87287 loop geom",
        "neighbor 0.3 bin",
        "neigh_modify every 1 delay 0 check yes",
    };
    if (forces != Forces::octocell) {
        commands.push_back("pair_style lj/cut 2.5");
        commands.push_back("pair_coeff 1 1 1.0 1.0 2.5");
    } else {
        // No pair style: the ghost layer is set directly, cutoff + skin as lj/cut's would be.
        commands.push_back("comm_modify cutoff 2.8");
    }
    if (forces != Forces::native) {
        commands.push_back("fix octocell all external pf/callback 1 1");
        if (forces == Forces::octocell) commands.push_back("fix_modify octocell energy yes virial yes");
    }
    commands.push_back("fix integrate all nve");
    commands.push_back("thermo_style custom step pe ke etotal press");
    for (const auto &command : commands) lammps_command(lmp, command.c_str());
    fail_if(lammps_has_error(lmp), "a LAMMPS command failed");
    c.lmp = lmp;
    c.check = forces == Forces::both;
    c.options = octocell_options_default(cutoff);
    c.options.skin = skin;
    c.options.n_threads = 1;  // one rank per core
    c.options.return_shifts = false;
    if (forces != Forces::native) lammps_set_fix_external_callback(lmp, "octocell", callback, &c);
    return lmp;
}

void close_lammps(void *lmp, Context &c) {
    lammps_close(lmp);
    octocell_neighbor_list_free(&c.list);
    octocell_neighbor_list_free(&c.newton_list);
    octocell_neighbor_list_free(&c.serial);
}

double reduce_max(double v) {
    double out;
    MPI_Allreduce(&v, &out, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
    return out;
}

long reduce_sum(long v) {
    long out;
    MPI_Allreduce(&v, &out, 1, MPI_LONG, MPI_SUM, MPI_COMM_WORLD);
    return out;
}

int run_check(const Settings &s, int rank, int ranks) {
    Context c;
    void *lmp = open_lammps(s, Forces::both, s.newton, c);
    lammps_command(lmp, ("run " + std::to_string(s.steps)).c_str());
    const double relative = reduce_max(c.largest_relative_force), scaled = reduce_max(c.largest_scaled_force);
    const long mismatches = reduce_sum(c.list_mismatches), compared = reduce_sum(c.lammps_pairs);
    const long calls = c.calls;
    const double natoms = lammps_get_natoms(lmp);
    close_lammps(lmp, c);
    bool ok = scaled <= 1e-10 && c.union_mismatches == 0 && (s.newton || mismatches == 0);
    if (rank == 0) {
        std::printf("check, %d rank(s), newton %s, %.0f atoms, %ld steps:\n", ranks, s.newton ? "on" : "off", natoms,
                    calls);
        std::printf("  forces: largest |f_octocell - f_lammps| %.3e of the rms force, %.3e of the atom's own force\n",
                    scaled, relative);
        if (!s.newton)
            std::printf("  newton off, each rank's pairs vs LAMMPS's neighbour list: %ld pairs compared, %ld differ\n",
                        compared, mismatches);
        std::printf("  newton on, union over ranks vs the serial list: %ld pairs vs %ld, %ld differ\n", c.union_pairs,
                    c.serial_pairs, c.union_mismatches);
        std::printf("  %s\n", ok ? "PASS" : "FAIL");
    }
    return ok ? EXIT_SUCCESS : EXIT_FAILURE;
}

// Potential energy and pressure of every step, by lj/cut and by octocell, from the same start.
int run_energy(const Settings &s, int rank, int ranks) {
    std::vector<double> pe[2], press[2];
    long rebuilds = 0;
    for (int k = 0; k < 2; k++) {
        Context c;
        void *lmp = open_lammps(s, k == 0 ? Forces::native : Forces::octocell, false, c);
        lammps_command(lmp, "run 0 post no");
        for (int step = 0; step <= s.steps; step++) {
            if (step > 0) lammps_command(lmp, "run 1 pre no post no");
            pe[k].push_back(lammps_get_thermo(lmp, "pe"));
            press[k].push_back(lammps_get_thermo(lmp, "press"));
        }
        if (k == 1) rebuilds = octocell_rebuild_count(&c.list);
        close_lammps(lmp, c);
    }
    auto largest = [&](const std::vector<double> *v, int upto) {
        double m = 0;
        for (int step = 0; step <= upto; step++)
            m = std::max(m, std::abs(v[1][step] - v[0][step]) / std::abs(v[0][step]));
        return m;
    };
    const int first = std::min(100, s.steps);
    const double pe_first = largest(pe, first), pe_all = largest(pe, s.steps);
    const double press_first = largest(press, first), press_all = largest(press, s.steps);
    const bool ok = pe_first <= 1e-12;
    if (rank == 0) {
        std::printf("energy, %d rank(s), newton off, %d steps, octocell rank 0: %ld list builds:\n", ranks, s.steps,
                    rebuilds);
        std::printf("  pe per atom: step 0 %.15f (lj/cut) %.15f (octocell)\n", pe[0][0], pe[1][0]);
        std::printf("  largest relative difference of pe: steps 0-%d %.3e, steps 0-%d %.3e\n", first, pe_first,
                    s.steps, pe_all);
        std::printf("  largest relative difference of pressure: steps 0-%d %.3e, steps 0-%d %.3e\n", first,
                    press_first, s.steps, press_all);
        std::printf("  pe at step %d: %.12f (lj/cut) %.12f (octocell)\n", s.steps, pe[0][s.steps], pe[1][s.steps]);
        std::printf("  %s\n", ok ? "PASS" : "FAIL");
    }
    return ok ? EXIT_SUCCESS : EXIT_FAILURE;
}

// Seconds of `run steps` on every rank.
double timed_run(void *lmp, int steps) {
    MPI_Barrier(MPI_COMM_WORLD);
    const double t0 = MPI_Wtime();
    lammps_command(lmp, ("run " + std::to_string(steps)).c_str());
    MPI_Barrier(MPI_COMM_WORLD);
    return MPI_Wtime() - t0;
}

// The three runs side by side: each warmed up by 100 steps, then timed in turn over several
// rounds (the machine is shared: the fastest round of each is reported).
int run_time(const Settings &s, int rank, int ranks) {
    constexpr int rounds = 3;
    Context contexts[3];
    void *lmp[3] = {open_lammps(s, Forces::native, true, contexts[0]),
                    open_lammps(s, Forces::native, false, contexts[1]),
                    open_lammps(s, Forces::octocell, false, contexts[2])};
    for (void *l : lmp) lammps_command(l, "run 100");
    double best[3] = {1e300, 1e300, 1e300}, search = 0, force = 0;
    long builds = 0;
    Context &c = contexts[2];
    for (int round = 0; round < rounds; round++) {
        for (int k = 0; k < 3; k++) {
            c.search_seconds = c.force_seconds = 0;
            const long builds0 = octocell_rebuild_count(&c.list);
            const double seconds = timed_run(lmp[k], s.steps);
            if (seconds < best[k]) {
                best[k] = seconds;
                if (k == 2) {
                    search = reduce_max(c.search_seconds);
                    force = reduce_max(c.force_seconds);
                    builds = octocell_rebuild_count(&c.list) - builds0;
                }
            }
        }
    }
    MPI_Bcast(best, 3, MPI_DOUBLE, 0, MPI_COMM_WORLD);
    const double natoms = lammps_get_natoms(lmp[2]);
    const int ghosts = nghost(lmp[2]);
    for (int k = 0; k < 3; k++) close_lammps(lmp[k], contexts[k]);
    if (rank == 0) {
        const double ms = 1e3 / s.steps;
        std::printf("time, %d rank(s), %.0f atoms (rank 0: %d ghosts), %d steps, fastest of %d rounds, ms per step:\n",
                    ranks, natoms, ghosts, s.steps, rounds);
        std::printf("  LAMMPS lj/cut newton on  %.3f\n", best[0] * ms);
        std::printf("  LAMMPS lj/cut newton off %.3f\n", best[1] * ms);
        std::printf("  octocell fix external    %.3f  (callback: octocell list %.3f, LJ force loop %.3f; %ld list "
                    "builds on rank 0)\n",
                    best[2] * ms, search * ms, force * ms, builds);
        std::printf("  ratio octocell / lj/cut newton on %.2f, / newton off %.2f\n", best[2] / best[0],
                    best[2] / best[1]);
    }
    return EXIT_SUCCESS;
}

}  // namespace

int main(int argc, char **argv) {
    MPI_Init(&argc, &argv);
    int rank, ranks;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &ranks);
    Settings s;
    bool usage = argc < 2;
    if (!usage) s.mode = argv[1];
    if (s.mode == "time") s.cells = 20;
    for (int k = 2; k < argc && !usage; k++) {
        const std::string arg = argv[k];
        if (arg == "--cells" && k + 1 < argc) s.cells = std::atoi(argv[++k]);
        else if (arg == "--steps" && k + 1 < argc) s.steps = std::atoi(argv[++k]);
        else if (arg == "--newton" && k + 1 < argc) s.newton = std::string(argv[++k]) == "on";
        else usage = true;
    }
    usage = usage || (s.mode != "check" && s.mode != "energy" && s.mode != "time") || s.cells < 4 || s.steps < 1;
    if (usage) {
        if (rank == 0)
            std::fprintf(stderr, "usage: %s check|energy|time [--cells N >= 4] [--steps N >= 1] [--newton on|off]\n",
                         argv[0]);
        MPI_Finalize();
        return EXIT_FAILURE;
    }
    int status = s.mode == "check" ? run_check(s, rank, ranks)
                 : s.mode == "energy" ? run_energy(s, rank, ranks)
                                      : run_time(s, rank, ranks);
    MPI_Finalize();
    return status;
}
