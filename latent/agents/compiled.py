"""Compiled pieces every tabular agent shares: the greatest action value and epsilon-greedy acting
with ties among maximal actions broken uniformly at random (one draw from the acting stream), the
registration of the two for a family that acts on its Q (:func:`acts_on_q`), and a cache-line
prefetch (:func:`prefetch`)."""

from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from latent.common.jit import njit
from latent.run.loop import act, implements, values


# Not inlined by numba (an IR inline site per call: 28 in the tabular family's loop, 44 in prioritized
# sweeping's, each a deep copy of the IR to compile): a separate function per argument types, which
# LLVM inlines at every call (the loop's machine code is the same; no call to it is left). Measured
# with benchmarks/compile.py: about 15% less compile. No reference counting: it takes no array it keeps.
@njit(nogil=True, cache=True, _nrt=False)
def max4(q, s):
    m = q[s, 0]
    for b in range(1, 4):
        if q[s, b] > m:
            m = q[s, b]
    return m


@njit(nogil=True, cache=True, inline="always")
def epsilon_greedy(q, s, epsilon, rng):
    """With probability ``epsilon`` a uniform action, else a maximal one, ties drawn uniformly.

    Draws: ``u < epsilon`` (only when epsilon > 0), then the action ``floor(u' * 4)``, or, among
    several maximal actions, ``floor(u' * ties)``: the i-th maximal action in the order up, down,
    left, right. A single maximal action takes no draw.
    """
    if epsilon > 0.0 and rng.random() < epsilon:
        return int(rng.random() * 4.0)
    m = max4(q, s)
    ties = 0
    for b in range(4):
        if q[s, b] == m:
            ties += 1
    if ties == 1:
        for b in range(4):
            if q[s, b] == m:
                return b
    pick = int(rng.random() * ties)
    for b in range(4):
        if q[s, b] == m:
            if pick == 0:
                return b
            pick -= 1
    return 3


def acts_on_q(params_class: type) -> None:
    """Register the loop's ``act`` and ``values`` (:mod:`latent.run.loop`) for the family of
    ``params_class``: it acts :func:`epsilon_greedy` on ``q`` with ``params.epsilon``, and ``q`` is
    its values at every step (``values`` does nothing). Every built-in family does both."""

    @implements(act, params_class)
    def _act(params, state, q, s, rng):
        return epsilon_greedy(q, s, params.epsilon, rng)

    @implements(values, params_class)
    def _values(params, state, q):
        return None


@intrinsic
def prefetch(typingctx, arr, i, j):
    """Ask the CPU to bring the cache line of ``arr[i, j]`` (``j`` unused for a 1-d array) into its
    caches: LLVM's ``llvm.prefetch`` (read, keep in all levels, data). No load, no result, no bounds
    check (a prefetch of any address is harmless), so it changes nothing but timing. Issued for several
    addresses ahead of their use, the misses are in flight together instead of one after another."""
    sig = types.void(arr, i, j)

    def codegen(context, builder, signature, args):
        aryty = signature.args[0]
        ary = context.make_array(aryty)(context, builder, args[0])
        index = [context.cast(builder, args[1], signature.args[1], types.intp)]
        if aryty.ndim == 2:
            index.append(context.cast(builder, args[2], signature.args[2], types.intp))
        ptr = cgutils.get_item_pointer(context, builder, aryty, ary, index, wraparound=False)
        i8p = ir.IntType(8).as_pointer()
        i32 = ir.IntType(32)
        fn = cgutils.get_or_insert_function(
            builder.module, ir.FunctionType(ir.VoidType(), [i8p, i32, i32, i32]), "llvm.prefetch.p0i8"
        )
        builder.call(fn, [builder.bitcast(ptr, i8p), i32(0), i32(3), i32(1)])
        return context.get_dummy_value()

    return sig, codegen
