#include "synthetic.hpp"

namespace fb::bubbles::test {

CellBlock dense_bed(int nx, int nz, double h, double c_emulsion) {
    CellBlock b = CellBlock::planar_block(nx, nz, h, h, h);
    b.conc.assign(b.size(), c_emulsion);
    return b;
}

int paint(CellBlock& b, const Void& v) {
    int n = 0;
    for (int k = 0; k < b.n[2]; ++k)
        for (int i = 0; i < b.n[0]; ++i) {
            const double x = b.lo[0] + (i + 0.5) * b.h[0], z = b.lo[2] + (k + 0.5) * b.h[2];
            const double r = (x - v.xc) * (x - v.xc) / (v.a * v.a) + (z - v.zc) * (z - v.zc) / (v.b * v.b);
            if (r < 1.0) {
                b.eps[b.index(i, 0, k)] = v.eps;
                b.conc[b.index(i, 0, k)] = v.conc;
                ++n;
            }
        }
    return n;
}

} // namespace fb::bubbles::test

namespace fb::bubbles::test {

CellBlock dense_box(int nx, int ny, int nz, double h, double c_emulsion) {
    CellBlock b;
    b.n = {nx, ny, nz};
    b.h = {h, h, h};
    b.eps.assign(b.size(), 0.4);
    b.conc.assign(b.size(), c_emulsion);
    return b;
}

int paint(CellBlock& b, const Ellipsoid& e) {
    int n = 0;
    for (int k = 0; k < b.n[2]; ++k)
        for (int j = 0; j < b.n[1]; ++j)
            for (int i = 0; i < b.n[0]; ++i) {
                const double x = b.lo[0] + (i + 0.5) * b.h[0], y = b.lo[1] + (j + 0.5) * b.h[1],
                             z = b.lo[2] + (k + 0.5) * b.h[2];
                const double r = (x - e.xc) * (x - e.xc) / (e.a * e.a) +
                                 (y - e.yc) * (y - e.yc) / (e.b * e.b) +
                                 (z - e.zc) * (z - e.zc) / (e.c * e.c);
                if (r < 1.0) {
                    b.eps[b.index(i, j, k)] = e.eps;
                    b.conc[b.index(i, j, k)] = e.conc;
                    ++n;
                }
            }
    return n;
}

} // namespace fb::bubbles::test
