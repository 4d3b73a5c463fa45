// vector_math.hpp — overflow-safe normalisation, the one home of it.
//
// Public (and self-contained: glm only) because the public optics API
// (optics.hpp) normalises with it, and every stage of the library may use
// public headers; an internal src/base header could not be included by
// optics.hpp. The scene (triangle normals) and the tracer (ray offsets) use
// it too, so a unit vector is made the same way everywhere.
#pragma once
#include <algorithm>
#include <cmath>
#include <limits>

#include <glm/glm.hpp>

namespace shadelab {

// v / |v| without over- or underflow: v is divided by its largest
// |component| first, so the squared length lies in [1, 3] (a cross product
// of 1e-160 vectors would square to a subnormal, of 1e160 ones to Inf).
// Written without a branch, so that a loop of them vectorises (the
// renderer's glass rays, optics.hpp): ok is false for a zero or non-finite
// v, and the result is then meaningless (it may be NaN) and must not be used.
template <class T, glm::qualifier Q>
glm::vec<3, T, Q> unit_vector_select(glm::vec<3, T, Q> v, bool& ok) {
    const T ax = std::abs(v.x), ay = std::abs(v.y), az = std::abs(v.z);
    const T largest = std::numeric_limits<T>::max();
    // std::max(ax, std::max(ay, az)), on values: std::max returns a reference,
    // and a select between addresses keeps g++ from vectorising a loop of these.
    const T myz = ay < az ? az : ay;
    const T m = ax < myz ? myz : ax;
    // & rather than &&: both are the same here, and g++ 12 vectorises only the first.
    ok = (ax <= largest) & (ay <= largest) & (az <= largest) & (m > T(0));  // false for NaN and Inf
    const glm::vec<3, T, Q> w = v / m;
    return w / std::sqrt(glm::dot(w, w));
}

// out = v / |v| (unit_vector_select). False (out untouched) for a zero or
// non-finite v. For float and double.
template <class T, glm::qualifier Q>
bool unit_vector(glm::vec<3, T, Q> v, glm::vec<3, T, Q>& out) {
    bool ok;
    const glm::vec<3, T, Q> u = unit_vector_select(v, ok);
    if (ok) out = u;
    return ok;
}

}  // namespace shadelab
