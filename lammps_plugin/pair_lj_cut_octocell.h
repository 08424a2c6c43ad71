// pair_style lj/cut/octocell: LAMMPS's lj/cut with its pairs found by octocell instead of a
// LAMMPS neighbour list. The same coefficients, mixing, offset, tail correction, energy and
// virial tallies as lj/cut; newton on and off.
//
// Its candidate pairs come from octocell's ghost mode (owned atoms first, then LAMMPS's ghosts,
// no periodic axis: the ghosts are the periodic images) at cutoff + skin, LAMMPS's `neighbor`
// skin: searched afresh each time LAMMPS reneighbours (when its `neigh_modify every/delay/check`
// say so) and kept in between, exactly as LAMMPS keeps its own list. No LAMMPS neighbour list
// is requested, so LAMMPS bins nothing for this pair style.
#ifndef LMP_PAIR_LJ_CUT_OCTOCELL_H
#define LMP_PAIR_LJ_CUT_OCTOCELL_H

#include "octocell.h"
#include "pair.h"

#include <cstdint>
#include <vector>

namespace LAMMPS_NS {

class PairLJCutOctocell : public Pair {
 public:
  explicit PairLJCutOctocell(class LAMMPS *);
  ~PairLJCutOctocell() override;

  void compute(int, int) override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  void init_style() override;
  double init_one(int, int) override;
  double single(int, int, int, int, double, double, double, double &) override;
  double memory_usage() override;

 private:
  double cut_global;
  double **cut, **epsilon, **sigma;
  double **lj1, **lj2, **lj3, **lj4, **offset;
  octocell_neighbor_list list;
  octocell_options options;
  bigint searched_at;  // neighbor->ncalls when the candidates were searched
  // The candidates per owned atom i (LAMMPS's numneigh/firstneigh shape): neighbours[first[i]
  // .. first[i + 1]], so that the force loop keeps x_i and f_i in registers.
  std::vector<std::size_t> first;
  std::vector<std::uint32_t> neighbours;
  std::vector<int> neighbour_types;  // the type of each neighbour, read without a gather
  std::vector<double> del, fpair;  // one row's vectors and force factors

  void allocate();
  void find_pairs();
};

}  // namespace LAMMPS_NS

#endif
