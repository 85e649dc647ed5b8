#include <pybind11/pybind11.h>
PYBIND11_MODULE(_native, m) { m.attr("__version__") = VITRIFY_VERSION; }
