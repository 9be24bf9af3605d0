#pragma once
// Synthetic porosity / tracer fields for the bubble tests: a dense bed (eps = 0.4) with
// elliptic (planar) or ellipsoidal (3-D) voids whose cells are those with centres inside.
#include "systems/bubbles/cell_block.hpp"

namespace fb::bubbles::test {

struct Void {
    double xc, zc, a, b; // centre, semi-axes in x and z [m]
    double eps = 1.0;
    double conc = 0.0;   // C inside [mol/L]
};

// nx x nz planar cells of size h, depth h; emulsion eps 0.4, C = c_emulsion.
CellBlock dense_bed(int nx, int nz, double h, double c_emulsion = 0.0);

// Paints the void into the block; returns the number of cells painted.
int paint(CellBlock& b, const Void& v);

struct Ellipsoid {
    double xc, yc, zc, a, b, c; // centre, semi-axes in x, y and z [m]
    double eps = 1.0;
    double conc = 0.0;
};

// nx x ny x nz cells of size h (a 3-D block); emulsion eps 0.4, C = c_emulsion.
CellBlock dense_box(int nx, int ny, int nz, double h, double c_emulsion = 0.0);

// Paints the ellipsoid into a 3-D block; returns the number of cells painted.
int paint(CellBlock& b, const Ellipsoid& e);

} // namespace fb::bubbles::test
