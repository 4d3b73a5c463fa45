// shade.cpp — one instantiation of the shading kernel per effect combination.
#include "shade.hpp"

namespace shadelab {

namespace {
template <Reflection R, bool A, bool D, bool S>
void kernel(const ShadePoints& s, int n, const LightArrays& l, float* r, float* g, float* b) {
    shade_points<R, A, D, S>(s, n, l, r, g, b);
}

template <Reflection R>
ShadeKernel pick(bool a, bool d, bool s) {
    // Index = a*4 + d*2 + s: the eight combinations as a table, no chain of ifs.
    static constexpr ShadeKernel table[8] = {
        kernel<R, false, false, false>, kernel<R, false, false, true>, kernel<R, false, true, false>,
        kernel<R, false, true, true>,   kernel<R, true, false, false>, kernel<R, true, false, true>,
        kernel<R, true, true, false>,   kernel<R, true, true, true>};
    return table[(a ? 4 : 0) + (d ? 2 : 0) + (s ? 1 : 0)];
}
}  // namespace

ShadeKernel select_kernel(const KernelFlags& f) {
    return f.reflection == Reflection::phong ? pick<Reflection::phong>(f.ambient, f.diffuse, f.specular)
                                             : pick<Reflection::blinn>(f.ambient, f.diffuse, f.specular);
}

}  // namespace shadelab
