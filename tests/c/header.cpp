// The header must compile as C++ (extern "C" guards) with every warning an error.
#include "octocell.h"

int main() {
    octocell_options options = octocell_options_default(1.0);
    octocell_neighbor_list list = {};
    octocell_status status = octocell_neighbors(nullptr, 0, nullptr, nullptr, &options, &list);
    octocell_neighbor_list_free(&list);
    return status == OCTOCELL_OK ? 0 : 1;
}
