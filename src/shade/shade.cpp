// shade.cpp — one instantiation of the shading kernel per effect combination.
//
// The kernels are compiled with GCC's first instruction scheduler on
// (-fschedule-insns, register-pressure aware: -fsched-pressure; the
// Makefile's KERNEL_SCHEDULE, for this file only), which x86 builds leave
// off. A block of 8 points through 2 lights is one basic
// block of ~250 instructions with two long chains (sqrt -> div -> ... ->
// log2's div -> two polynomials), one per light. Scheduled before register
// allocation, the two lights' divides and square roots are interleaved
// and issue back to back; in g++'s default order they come one light after
// the other, and the out-of-order window cannot find the second light's
// work early enough. Same instructions, same bits: only their order
// changes (test Kernel.LanesGiveTheBitsOfThePasses, the goldens). Measured
// in README "Performance" (the plain kernel on eight lanes).
#include "shade/shade.hpp"

namespace shadelab {

namespace {
template <Reflection R, bool A, bool D, bool S, bool N>
void kernel(const ShadePoints& s, int n, const LightArrays& l, float* r, float* g, float* b) {
    shade_points<R, A, D, S, N>(s, n, l, r, g, b);
}

template <Reflection R, bool N>
ShadeKernel pick(bool a, bool d, bool s) {
    // Index = a*4 + d*2 + s: the eight combinations as a table, no chain of ifs.
    static constexpr ShadeKernel table[8] = {
        kernel<R, false, false, false, N>, kernel<R, false, false, true, N>, kernel<R, false, true, false, N>,
        kernel<R, false, true, true, N>,   kernel<R, true, false, false, N>, kernel<R, true, false, true, N>,
        kernel<R, true, true, false, N>,   kernel<R, true, true, true, N>};
    return table[(a ? 4 : 0) + (d ? 2 : 0) + (s ? 1 : 0)];
}
}  // namespace

ShadeKernel select_kernel(const KernelFlags& f) {
    const bool a = f.ambient, d = f.diffuse, s = f.specular;
    if (f.reflection == Reflection::phong)
        return f.normalized ? pick<Reflection::phong, true>(a, d, s) : pick<Reflection::phong, false>(a, d, s);
    return f.normalized ? pick<Reflection::blinn, true>(a, d, s) : pick<Reflection::blinn, false>(a, d, s);
}

}  // namespace shadelab
