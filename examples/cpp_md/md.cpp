// A minimal molecular-dynamics loop on octocell, for C++ codes that are not on LAMMPS:
// Lennard-Jones atoms (FCC lattice at density 0.8442, temperature 1.44, LJ units) in a
// periodic cube, velocity Verlet, forces from octocell's Verlet list (half list with vectors,
// candidates reused while the skin allows). `--check` compares the last forces with an
// all-pairs sum over the minimum images and fails above 1e-12 relative.
//
//   octocell_md [--cells 6] [--steps 1000] [--dt 0.005] [--skin 0.3] [--check]
#include <octocell.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

namespace {

constexpr double cutoff = 2.5;

struct Atoms {
    std::vector<double> x, v, f;  // n x 3 each
    double side = 0;
    std::size_t size() const { return x.size() / 3; }
};

Atoms fcc_lattice(int cells, double density, double temperature) {
    Atoms a;
    const double cell = std::cbrt(4.0 / density);
    a.side = cells * cell;
    const double basis[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
    for (int i = 0; i < cells; i++)
        for (int j = 0; j < cells; j++)
            for (int k = 0; k < cells; k++)
                for (const auto &b : basis) {
                    a.x.push_back((i + b[0]) * cell);
                    a.x.push_back((j + b[1]) * cell);
                    a.x.push_back((k + b[2]) * cell);
                }
    std::mt19937_64 rng(87287);
    std::normal_distribution<double> gauss;
    a.v.resize(a.x.size());
    for (double &v : a.v) v = gauss(rng);
    double mean[3] = {0, 0, 0}, kinetic = 0;
    const std::size_t n = a.size();
    for (std::size_t i = 0; i < n; i++)
        for (int c = 0; c < 3; c++) mean[c] += a.v[3 * i + c] / n;
    for (std::size_t i = 0; i < n; i++)
        for (int c = 0; c < 3; c++) {
            a.v[3 * i + c] -= mean[c];
            kinetic += 0.5 * a.v[3 * i + c] * a.v[3 * i + c];
        }
    const double scale = std::sqrt(temperature * 1.5 * (n - 1) / kinetic);
    for (double &v : a.v) v *= scale;
    a.f.assign(a.x.size(), 0.0);
    return a;
}

// Pair force factor F/r and shifted energy of the LJ potential at r^2 (epsilon = sigma = 1).
inline void lennard_jones(double r2, double &f_over_r, double &energy) {
    const double r2inv = 1.0 / r2, r6inv = r2inv * r2inv * r2inv;
    constexpr double c6 = 1.0 / (cutoff * cutoff * cutoff * cutoff * cutoff * cutoff);
    f_over_r = r6inv * (48.0 * r6inv - 24.0) * r2inv;
    energy = 4.0 * r6inv * (r6inv - 1.0) - 4.0 * c6 * (c6 - 1.0);
}

// Forces and potential energy from octocell's list; returns the energy.
double compute_forces(Atoms &a, const octocell_options &options, octocell_neighbor_list &list) {
    const double box[9] = {a.side, 0, 0, 0, a.side, 0, 0, 0, a.side};
    const bool periodic[3] = {true, true, true};
    octocell_status status = octocell_neighbors(a.x.data(), a.size(), box, periodic, &options, &list);
    if (status != OCTOCELL_OK) {
        std::fprintf(stderr, "octocell: %s: %s\n", octocell_status_name(status), octocell_last_error());
        std::exit(EXIT_FAILURE);
    }
    std::fill(a.f.begin(), a.f.end(), 0.0);
    double energy = 0;
    // The per-atom layout (LAMMPS's numneigh / firstneigh): atom i's neighbours are rows
    // offsets[i] to offsets[i + 1] - 1, so its force is summed in registers.
    for (std::size_t i = 0; i < a.size(); i++) {
        double fi[3] = {0, 0, 0};
        for (std::size_t p = list.offsets[i]; p < list.offsets[i + 1]; p++) {
            const std::size_t j = list.neighbors[p];
            const double *r = &list.vectors[3 * p];  // x_j - x_i + S . box
            double f_over_r, e;
            lennard_jones(r[0] * r[0] + r[1] * r[1] + r[2] * r[2], f_over_r, e);
            energy += e;
            for (int c = 0; c < 3; c++) {
                fi[c] -= f_over_r * r[c];
                a.f[3 * j + c] += f_over_r * r[c];
            }
        }
        for (int c = 0; c < 3; c++) a.f[3 * i + c] += fi[c];
    }
    return energy;
}

// All pairs over the minimum images: the check of the last step's forces.
double largest_force_error(const Atoms &a) {
    const std::size_t n = a.size();
    std::vector<double> f(3 * n, 0.0);
    double largest = 0, scale = 0;
    for (std::size_t i = 0; i < n; i++)
        for (std::size_t j = i + 1; j < n; j++) {
            double r[3], r2 = 0;
            for (int c = 0; c < 3; c++) {
                r[c] = a.x[3 * j + c] - a.x[3 * i + c];
                r[c] -= a.side * std::round(r[c] / a.side);
                r2 += r[c] * r[c];
            }
            if (r2 >= cutoff * cutoff) continue;
            double f_over_r, e;
            lennard_jones(r2, f_over_r, e);
            for (int c = 0; c < 3; c++) {
                f[3 * i + c] -= f_over_r * r[c];
                f[3 * j + c] += f_over_r * r[c];
            }
        }
    for (std::size_t k = 0; k < 3 * n; k++) {
        largest = std::max(largest, std::abs(f[k] - a.f[k]));
        scale = std::max(scale, std::abs(f[k]));
    }
    return largest / scale;
}

double kinetic_energy(const Atoms &a) {
    double k = 0;
    for (double v : a.v) k += 0.5 * v * v;
    return k;
}

}  // namespace

int main(int argc, char **argv) {
    int cells = 6, steps = 1000;
    double dt = 0.005, skin = 0.3;
    bool check = false;
    for (int k = 1; k < argc; k++) {
        const std::string arg = argv[k];
        const bool has_value = k + 1 < argc;
        if (arg == "--cells" && has_value) cells = std::atoi(argv[++k]);
        else if (arg == "--steps" && has_value) steps = std::atoi(argv[++k]);
        else if (arg == "--dt" && has_value) dt = std::atof(argv[++k]);
        else if (arg == "--skin" && has_value) skin = std::atof(argv[++k]);
        else if (arg == "--check") check = true;
        else {
            std::fprintf(stderr, "usage: %s [--cells N] [--steps N] [--dt T] [--skin S] [--check]\n", argv[0]);
            return EXIT_FAILURE;
        }
    }
    if (cells < 2 || steps < 0 || !(dt > 0)) {
        std::fprintf(stderr, "need --cells >= 2, --steps >= 0, --dt > 0\n");
        return EXIT_FAILURE;
    }
    Atoms atoms = fcc_lattice(cells, 0.8442, 1.44);
    octocell_options options = octocell_options_default(cutoff);
    options.return_shifts = false;
    options.return_vectors = true;
    options.layout = OCTOCELL_PER_ATOM;
    options.skin = skin;  // a bad skin is refused by octocell with OCTOCELL_INVALID_SKIN
    options.n_threads = 1;
    octocell_neighbor_list list = {0};

    double potential = compute_forces(atoms, options, list);
    const std::size_t n = atoms.size();
    const double start = (potential + kinetic_energy(atoms)) / n;
    const auto t0 = std::chrono::steady_clock::now();
    for (int step = 0; step < steps; step++) {
        for (std::size_t k = 0; k < 3 * n; k++) {
            atoms.v[k] += 0.5 * dt * atoms.f[k];
            atoms.x[k] += dt * atoms.v[k];
        }
        potential = compute_forces(atoms, options, list);
        for (std::size_t k = 0; k < 3 * n; k++) atoms.v[k] += 0.5 * dt * atoms.f[k];
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double end = (potential + kinetic_energy(atoms)) / n;
    std::printf("octocell %s: %zu atoms, %d steps, %.4f ms/step, %llu list builds, pairs %zu\n", octocell_version(), n,
                steps, 1e3 * seconds / std::max(steps, 1), (unsigned long long)octocell_rebuild_count(&list), list.length);
    std::printf("E/N start %.6f end %.6f, drift %.3e\n", start, end, end - start);
    octocell_neighbor_list_free(&list);
    if (check) {
        const double error = largest_force_error(atoms);
        std::printf("check: largest force difference against all pairs %.3e (relative to the largest force)\n", error);
        if (!(error <= 1e-12)) return EXIT_FAILURE;
    }
    return std::abs(end - start) < 1e-2 ? EXIT_SUCCESS : EXIT_FAILURE;
}
