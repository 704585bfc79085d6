"""Start-up: Taichi's small vector and matrix operations built directly instead of inlined.

Inside a kernel, Taichi 1.7 compiles ``R @ v``, ``a.cross(b)``, ``a.dot(b)``, ``v.norm()``,
``v.normalized()``, ``M.transpose()`` and ``v.sum()`` as inlined Taichi functions
(``taichi.lang.matrix_ops``): every call site runs the AST transformer over the function's source
again, unrolling its static loops node by node. In the step kernel that was ~40% of the frontend's
time, which every process pays even with a warm cache (the cache is looked up by the IR). Here the
same operations are built by calling the same expression builders directly, element by element in
the same order, so the kernel computes the same arithmetic: the IR differs only in the argument
copies Taichi makes and drops and in the order of some loads, so a kernel gets a new cache key, but
the LLVM IR Taichi compiles holds the same instructions and gives the same numbers
(tests/tiphys/test_frontend.py checks both). Anything else (Python scope, a shape not handled here,
a wrong argument) goes to Taichi's own version, with its own errors.
"""

from __future__ import annotations


def install() -> bool:
    """Replace the operations once per process; returns whether they are in place."""
    try:
        from taichi.lang import impl, matrix_ops, ops
        from taichi.lang.expr import Expr
        from taichi.lang.matrix import make_matrix
    except ImportError:
        return False
    if getattr(matrix_ops, "_tiphys_direct", False):
        return True
    names = ("matmul", "cross", "dot", "sum", "norm", "norm_sqr", "normalized", "transpose")
    if not all(hasattr(matrix_ops, n) for n in names):
        return False
    original = {n: getattr(matrix_ops, n) for n in names}

    def tensor(x, ndim):
        """x is a vector (ndim 1) or matrix (ndim 2) expression of a kernel being compiled."""
        return isinstance(x, Expr) and x.ptr.is_tensor() and len(x.get_shape()) == ndim

    def direct():
        return impl.inside_kernel() and impl.get_runtime().compiling_callable is not None

    def at(x, *index):
        return impl.subscript(None, x, *index)

    def arg(x):
        # an inlined function's argument is a local copy of the caller's value (Taichi's rule)
        return impl.expr_init(x)

    def reduce_sum(m):
        # Taichi's _reduce: the first element, then each next one added in order
        n = m.get_shape()[0]
        result = at(m, 0)
        for i in range(1, n):
            result = result + at(m, i)
        return result

    def length(m, eps):
        # Taichi's norm: the square root of the sum of squares, plus eps
        return ops.sqrt(reduce_sum(m * m) + eps)

    def dot(a, b):
        if not (direct() and tensor(a, 1) and tensor(b, 1) and a.get_shape() == b.get_shape()):
            return original["dot"](a, b)
        return reduce_sum(arg(a) * arg(b))

    def vsum(m):
        if not (direct() and tensor(m, 1)):
            return original["sum"](m)
        return reduce_sum(arg(m))

    def norm_sqr(m):
        if not (direct() and tensor(m, 1)):
            return original["norm_sqr"](m)
        m = arg(m)
        return reduce_sum(m * m)

    def norm(m, eps=0.0):
        if not (direct() and tensor(m, 1)):
            return original["norm"](m, eps)
        return length(arg(m), eps)

    def normalized(v, eps=0.0):
        if not (direct() and tensor(v, 1)):
            return original["normalized"](v, eps)
        v = arg(v)
        invlen = arg(1 / (length(v, 0.0) + eps))
        return invlen * v

    def cross(a, b):
        if not (direct() and tensor(a, 1) and tensor(b, 1) and a.get_shape() == (3,) and b.get_shape() == (3,)):
            return original["cross"](a, b)
        a, b = arg(a), arg(b)
        x = [at(a, i) for i in range(3)]
        y = [at(b, i) for i in range(3)]
        return make_matrix([x[1] * y[2] - x[2] * y[1], x[2] * y[0] - x[0] * y[2], x[0] * y[1] - x[1] * y[0]])

    def transpose(m):
        if not (direct() and tensor(m, 2)):
            return original["transpose"](m)
        r, c = m.get_shape()
        m = arg(m)
        return make_matrix([[at(m, i, j) for i in range(r)] for j in range(c)])

    def matmul(a, b):
        # matrix times vector or matrix: Taichi's _matmul_helper starts each entry at a zero of the
        # right type (a[0, 0] * b[0] * 0) and adds the products in order
        if not (direct() and tensor(a, 2) and (tensor(b, 1) or tensor(b, 2)) and a.get_shape()[1] == b.get_shape()[0]):
            return original["matmul"](a, b)
        n, k = a.get_shape()
        a, b = arg(a), arg(b)
        if tensor(b, 1):
            zero = arg(at(a, 0, 0) * at(b, 0) * 0)
            out = []
            for i in range(n):
                z = zero
                for j in range(k):
                    z = z + at(a, i, j) * at(b, j)
                out.append(z)
            return make_matrix(out)
        m = b.get_shape()[1]
        zero = arg(at(a, 0, 0) * at(b, 0, 0) * 0)
        rows = []
        for i in range(n):
            row = []
            for j in range(m):
                z = zero
                for q in range(k):
                    z = z + at(a, i, q) * at(b, q, j)
                row.append(z)
            rows.append(row)
        return make_matrix(rows)

    for name, fn in (("matmul", matmul), ("cross", cross), ("dot", dot), ("sum", vsum), ("norm", norm),
                     ("norm_sqr", norm_sqr), ("normalized", normalized), ("transpose", transpose)):
        setattr(matrix_ops, name, fn)
    matrix_ops._tiphys_direct = True
    return True
