"""Writing a batch kernel's output to memory: streaming (non-temporal) stores for outputs larger than the caches.

An ordinary store to a line that is not in cache first reads the line from memory (read for ownership), so an
output of 10⁶ IK poses (384 MB) costs twice its size in memory traffic. A non-temporal store of a whole 64-byte
line skips that read and bypasses the caches (Intel's optimization manual, §"Non-temporal stores"). It only pays
when the output outgrows the caches: below that the caller reads the result back from cache.

A kernel that streams assembles each block of poses in a small buffer and copies it out with `stream_out`,
which writes the aligned middle of the destination line by line with streaming stores and its ragged ends with
ordinary ones; one that does not writes the block in place.
"""

from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from armtwin.kinematics.elementary import inline

#: Outputs of at least this many bytes are streamed (twice the 4 MB L2 of the project's machine: smaller ones
#: are read back from cache by the caller).
STREAM_MIN_BYTES = 8 << 20
LINE_BYTES = 64
LINE_DOUBLES = LINE_BYTES // 8


@intrinsic
def store_line(typingctx, dst, i, src, j):
    """dst.flat[i:i + 8] = src.flat[j:j + 8] as one non-temporal store of a 64-byte line; &dst[i] must be
    64-byte aligned. LLVM's `!nontemporal` store: MOVNTPD on x86, STNP on ARM, a plain store elsewhere."""
    sig = types.void(dst, i, src, j)

    def codegen(context, builder, signature, args):
        dst_value, i_value, src_value, j_value = args
        dst_array = context.make_array(signature.args[0])(context, builder, dst_value)
        src_array = context.make_array(signature.args[2])(context, builder, src_value)
        line = ir.VectorType(ir.DoubleType(), LINE_DOUBLES)
        source = builder.bitcast(builder.gep(src_array.data, [j_value]), line.as_pointer())
        target = builder.bitcast(builder.gep(dst_array.data, [i_value]), line.as_pointer())
        store = builder.store(builder.load(source, align=8), target, align=LINE_BYTES)
        store.set_metadata("nontemporal", builder.module.add_metadata([ir.Constant(ir.IntType(32), 1)]))
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def store_fence(typingctx):
    """Orders the streaming stores before every later store (they bypass the cache's ordering): a seq_cst
    fence, which is MFENCE on x86."""
    sig = types.void()

    def codegen(context, builder, signature, args):
        builder.fence("seq_cst")
        return context.get_dummy_value()

    return sig, codegen


@inline
def stream_out(dst, start, src, count):
    """dst[start:start + count] = src[:count] for flat float arrays: the whole 64-byte lines of the destination
    by streaming stores, the ragged ends by ordinary ones (the caller ends its kernel with store_fence)."""
    m = 0
    address = int(dst.ctypes.data) + 8 * start  # int64: uint64 with int64 arithmetic would give float64
    if address % 8 == 0:
        head = (LINE_BYTES - address % LINE_BYTES) % LINE_BYTES // 8
        while m < min(head, count):
            dst[start + m] = src[m]
            m += 1
        while m + LINE_DOUBLES <= count:
            store_line(dst, start + m, src, m)
            m += LINE_DOUBLES
    while m < count:
        dst[start + m] = src[m]
        m += 1
