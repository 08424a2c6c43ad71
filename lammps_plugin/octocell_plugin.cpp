// `plugin load liboctocell_lammps.so` registers pair_style lj/cut/octocell.
#include "lammps.h"
#include "pair_lj_cut_octocell.h"

// The plugin record of LAMMPS's PLUGIN package (src/PLUGIN/lammpsplugin.h), declared here
// because the installed LAMMPS headers of the Python wheel do not ship that header.
extern "C" {
typedef void *(lammpsplugin_factory1)(void *);
typedef void *(lammpsplugin_factory2)(void *, int, char **);
typedef struct {
  const char *version;
  const char *style;
  const char *name;
  const char *info;
  const char *author;
  union {
    lammpsplugin_factory1 *v1;
    lammpsplugin_factory2 *v2;
  } creator;
  void *handle;
} lammpsplugin_t;
typedef void (*lammpsplugin_regfunc)(lammpsplugin_t *, void *);
}

using namespace LAMMPS_NS;

static void *lj_cut_octocell_creator(void *lmp) {
  return new PairLJCutOctocell(static_cast<LAMMPS *>(lmp));
}

extern "C" __attribute__((visibility("default"))) void lammpsplugin_init(void *lmp, void *handle, void *regfunc) {
  lammpsplugin_t plugin{};
  // The loader compares this with the running LAMMPS's version.
  plugin.version = static_cast<LAMMPS *>(lmp)->version;
  plugin.style = "pair";
  plugin.name = "lj/cut/octocell";
  plugin.info = "lj/cut with octocell's octree linked-list cell list for its pairs";
  plugin.author = "octocell developers";
  plugin.creator.v1 = lj_cut_octocell_creator;
  plugin.handle = handle;
  reinterpret_cast<lammpsplugin_regfunc>(regfunc)(&plugin, lmp);
}
