"""Fast, exact reading of a block of whitespace-separated decimal rows (a BVH motion block).

    parse_rows(data, n_cols, max_rows) -> (rows, n_cols) float64 array, or None

One compiled pass (numba) over the bytes: every line holding tokens must hold exactly
``n_cols`` of them (lines of only spaces/tabs are skipped), every token must be a plain decimal
``[+-]?(digits[.digits] | .digits)([eE][+-]?digits)?``.  A token is split into an integer
mantissa ``m`` (at most :data:`MAX_DIGITS` significant digits) and a power of ten ``p``; when
``m < 2**53`` and ``|p| <= 22`` both ``m`` and ``10**|p|`` are exact doubles, so one IEEE
multiplication or division gives the correctly rounded value (Clinger's fast path), i.e. the
same bits as Python's ``float(token)``.  Longer mantissas (up to :data:`MAX_DIGITS` digits,
e.g. the 17 of a shortest round-trip ``repr``) and exponents up to 10**308 go through the
Eisel-Lemire algorithm (D. Lemire, "Number parsing at a gigabyte per second", 2021): the
mantissa times a 128-bit truncation of 5**p, correctly rounded whenever the truncated bits
cannot change the result, which it checks; it gives up on the rare ambiguous products (and on
subnormals).  The few tokens left (more digits, huge exponents, ambiguous cases) are noted by
position and converted afterwards with ``float()``.

Anything unexpected (another byte, a malformed token, a row of the wrong length, more rows
than ``max_rows``, a value that is not finite, too many slow tokens) makes ``parse_rows``
return ``None``: the caller then takes its careful path, which names the bad line.  So this
module never decides what is an error, it only reads the good case quickly.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: significant digits kept in the int64 mantissa (10**18 < 2**63); longer tokens are slow ones
MAX_DIGITS = 18
#: mantissas below this are exact doubles
EXACT_MANTISSA = 2 ** 53
#: 10**k is an exact double for k up to this
MAX_EXACT_POW10 = 22
#: exponent digits beyond this magnitude are not accumulated (the token is slow anyway)
EXPONENT_CAP = 100_000
#: at most this fraction of the values may need ``float()`` before the fast path gives up
MAX_SLOW_FRACTION = 1 / 16
#: ... but never fewer than this many
MIN_SLOW_CAPACITY = 1024

#: kernel status codes
OK, BAD_BYTE, BAD_TOKEN, ROW_LENGTH, TOO_MANY_ROWS, TOO_MANY_SLOW = range(6)
#: the bytes of the grammar (ASCII)
_SPACE, _TAB, _NL = 32, 9, 10
_PLUS, _MINUS, _DOT, _ZERO, _NINE = 43, 45, 46, 48, 57
_E_UPPER, _E_LOWER = 69, 101

_POW10 = np.array([10.0 ** k for k in range(MAX_EXACT_POW10 + 1)])

#: decimal exponents covered by the 128-bit power-of-five table (beyond: 0 or inf anyway)
MIN_POW5, MAX_POW5 = -342, 308
#: exponents where a product can sit exactly halfway between two doubles (ties to even)
MIN_TIE_POW, MAX_TIE_POW = -4, 23
#: exponents where a 128-bit truncated power of five is exact or where an all-ones low word
#: still rounds correctly (5**55 < 2**128; 5**27 < 2**64)
MIN_SAFE_POW, MAX_SAFE_POW = -27, 55


def _pow5_table() -> tuple[np.ndarray, np.ndarray]:
    """High and low 64-bit words of 5**q normalised to 128 bits (top bit set), q in MIN..MAX.

    Non-negative q: 5**q truncated; negative q: floor(2**b / 5**-q) + 1 truncated, an
    over-estimate, as the error analysis of the algorithm requires.
    """
    hi, lo = [], []
    for q in range(MIN_POW5, MAX_POW5 + 1):
        if q >= 0:
            v = 5 ** q
            n = v.bit_length()
            v = v << (128 - n) if n < 128 else v >> (n - 128)
        else:
            d = 5 ** -q
            z = d.bit_length()
            b = z + 127 if q >= MIN_SAFE_POW else 2 * z + 128
            v = (1 << b) // d + 1
            v >>= max(0, v.bit_length() - 128)
        hi.append(v >> 64)
        lo.append(v & (2 ** 64 - 1))
    return np.array(hi, dtype=np.uint64), np.array(lo, dtype=np.uint64)


_POW5_HI, _POW5_LO = _pow5_table()
_U32 = np.uint64(0xFFFFFFFF)
_ALL_ONES = np.uint64(0xFFFFFFFFFFFFFFFF)
_TOP_BIT = np.uint64(1 << 63)
#: explicit mantissa bits of a double and the exponent bias
_MANT_BITS, _BIAS, _INF_EXP = 52, 1023, 0x7FF
#: product bits that must not all be ones for one multiplication to suffice (55 = 52 + 3)
_PRECISION_MASK = np.uint64(0xFFFFFFFFFFFFFFFF >> 55)


@njit(cache=True)
def _mul128(a, b):
    """(high, low) 64-bit words of the 128-bit product of uint64 ``a`` and ``b``."""
    s32 = np.uint64(32)
    a0, a1 = a & _U32, a >> s32
    b0, b1 = b & _U32, b >> s32
    p00, p01, p10, p11 = a0 * b0, a0 * b1, a1 * b0, a1 * b1
    mid = (p00 >> s32) + (p01 & _U32) + (p10 & _U32)
    low = (mid << s32) | (p00 & _U32)
    high = p11 + (p01 >> s32) + (p10 >> s32) + (mid >> s32)
    return high, low


@njit(cache=True)
def _eisel_lemire(m, q, pow5_hi, pow5_lo):
    """Bits of the double nearest to ``m * 10**q`` (m > 0, < 2**63) -> (ok, bits).

    ``ok`` is False where the 128-bit product cannot decide the rounding, for subnormal and
    for infinite results: the caller then uses ``float()``.
    """
    w = np.uint64(m)
    lz = 0
    step = 32
    while step:  # normalise: shift the top set bit to bit 63, in halving steps
        if w < (np.uint64(1) << np.uint64(64 - step)):
            w = w << np.uint64(step)
            lz += step
        step >>= 1
    k = q - MIN_POW5
    high, low = _mul128(w, pow5_hi[k])
    if high & _PRECISION_MASK == _PRECISION_MASK:
        high2, _ = _mul128(w, pow5_lo[k])
        new_low = low + high2
        if new_low < low:
            high += np.uint64(1)
        low = new_low
    if low == _ALL_ONES and not (MIN_SAFE_POW <= q <= MAX_SAFE_POW):
        return False, np.uint64(0)
    upper = int(high >> np.uint64(63))
    shift = np.uint64(upper + 64 - _MANT_BITS - 3)
    mant = high >> shift
    # binary exponent: floor(q * log2(10)) from a 16-bit fixed-point log2(10) = 217706 / 2**16
    power2 = ((q * 217706) >> 16) + 63 + upper - lz + _BIAS
    if power2 <= 0:
        return False, np.uint64(0)
    if (low <= np.uint64(1) and MIN_TIE_POW <= q <= MAX_TIE_POW
            and mant & np.uint64(3) == np.uint64(1) and (mant << shift) == high):
        mant = mant & ~np.uint64(1)
    mant = (mant + (mant & np.uint64(1))) >> np.uint64(1)
    if mant >= (np.uint64(2) << np.uint64(_MANT_BITS)):
        mant = np.uint64(1) << np.uint64(_MANT_BITS)
        power2 += 1
    if power2 >= _INF_EXP:
        return False, np.uint64(0)
    mant = mant & ~(np.uint64(1) << np.uint64(_MANT_BITS))
    return True, (np.uint64(power2) << np.uint64(_MANT_BITS)) | mant


@njit(cache=True)
def _eisel_lemire_into(m, q, neg, pow5_hi, pow5_lo, out_bits, k):
    """Write the double nearest to (-1 if neg) * m * 10**q into out_bits[k]; False if unsure."""
    ok, b = _eisel_lemire(m, q, pow5_hi, pow5_lo)
    if ok:
        out_bits[k] = (b | _TOP_BIT) if neg else b
    return ok


@njit(cache=True)
def _scan(buf, n_cols, max_rows, pow10, pow5_hi, pow5_lo, out, out_bits, slow_at, slow_start,
          slow_end):
    """Parse ``buf`` (uint8) into ``out`` (max_rows * n_cols,), row-major.

    ``out_bits`` is ``out`` viewed as uint64 (Eisel-Lemire writes the bits).

    Tokens the fast path cannot convert exactly leave ``out`` untouched; their flat index and
    byte span go to ``slow_at``/``slow_start``/``slow_end``.  Returns (status, rows, n_slow).
    """
    n = buf.shape[0]
    cap = slow_at.shape[0]
    i = 0
    row = 0
    col = 0
    n_slow = 0
    while i < n:
        c = buf[i]
        if c == _SPACE or c == _TAB:
            i += 1
            continue
        if c == _NL:
            if col != 0:
                if col != n_cols:
                    return ROW_LENGTH, row, n_slow
                row += 1
                col = 0
            i += 1
            continue
        # a token starts here
        if col >= n_cols:
            return ROW_LENGTH, row, n_slow
        if row >= max_rows:
            return TOO_MANY_ROWS, row, n_slow
        start = i
        neg = False
        if c == _PLUS or c == _MINUS:
            neg = c == _MINUS
            i += 1
        m = np.int64(0)
        nd = 0  # significant digits in m
        p = 0  # power of ten applied to m
        n_digits = 0  # mantissa digits seen (int + fraction)
        long_mantissa = False
        while i < n and _ZERO <= buf[i] <= _NINE:
            d = buf[i] - _ZERO
            if nd < MAX_DIGITS:
                if m != 0 or d != 0:
                    m = m * 10 + d
                    nd += 1
            else:
                long_mantissa = True
            n_digits += 1
            i += 1
        if i < n and buf[i] == _DOT:
            i += 1
            while i < n and _ZERO <= buf[i] <= _NINE:
                d = buf[i] - _ZERO
                if nd < MAX_DIGITS:
                    if m != 0 or d != 0:
                        m = m * 10 + d
                        nd += 1
                    p -= 1
                else:
                    long_mantissa = True
                n_digits += 1
                i += 1
        if n_digits == 0:
            return BAD_TOKEN, row, n_slow
        if i < n and (buf[i] == _E_UPPER or buf[i] == _E_LOWER):
            i += 1
            eneg = False
            if i < n and (buf[i] == _PLUS or buf[i] == _MINUS):
                eneg = buf[i] == _MINUS
                i += 1
            e = 0
            e_digits = 0
            while i < n and _ZERO <= buf[i] <= _NINE:
                if e < EXPONENT_CAP:
                    e = e * 10 + (buf[i] - _ZERO)
                e_digits += 1
                i += 1
            if e_digits == 0:
                return BAD_TOKEN, row, n_slow
            p += -e if eneg else e
        if i < n:
            c = buf[i]
            if not (c == _SPACE or c == _TAB or c == _NL):
                return BAD_BYTE, row, n_slow
        k = row * n_cols + col
        if m == 0 and not long_mantissa:
            out[k] = -0.0 if neg else 0.0
        elif not long_mantissa and m < EXACT_MANTISSA and -MAX_EXACT_POW10 <= p <= MAX_EXACT_POW10:
            x = np.float64(m)
            if p >= 0:
                x = x * pow10[p]
            else:
                x = x / pow10[-p]
            out[k] = -x if neg else x
        elif not long_mantissa and MIN_POW5 <= p <= MAX_POW5 and _eisel_lemire_into(
                m, p, neg, pow5_hi, pow5_lo, out_bits, k):
            pass
        else:
            if n_slow >= cap:
                return TOO_MANY_SLOW, row, n_slow
            slow_at[n_slow] = k
            slow_start[n_slow] = start
            slow_end[n_slow] = i
            n_slow += 1
        col += 1
    if col != 0:
        if col != n_cols:
            return ROW_LENGTH, row, n_slow
        row += 1
    return OK, row, n_slow


def parse_rows(data: bytes, n_cols: int, max_rows: int) -> np.ndarray | None:
    """(rows, n_cols) float64 values of the ASCII rows in ``data`` (LF line ends), or None.

    ``None`` means "not the simple good case" (see the module docstring): a byte other than
    digits, signs, '.', 'e'/'E', space, tab and LF, a malformed token, a row whose length is
    not ``n_cols``, more than ``max_rows`` rows, a non-finite value, or more slow tokens than
    :data:`MAX_SLOW_FRACTION` of the values.  Values equal Python's ``float()`` bit for bit.
    """
    # a row takes at least 2 * n_cols - 1 bytes and its line end: this bounds the output even
    # where max_rows comes from a damaged count
    max_rows = min(max_rows, (len(data) + 1) // (2 * n_cols)) if n_cols > 0 else 0
    if max_rows < 1:
        return None
    buf = np.frombuffer(data, dtype=np.uint8)
    size = max_rows * n_cols
    cap = max(MIN_SLOW_CAPACITY, int(size * MAX_SLOW_FRACTION))
    out = np.empty(size, dtype=np.float64)
    slow_at = np.empty(cap, dtype=np.int64)
    slow_start = np.empty(cap, dtype=np.int64)
    slow_end = np.empty(cap, dtype=np.int64)
    status, rows, n_slow = _scan(buf, n_cols, max_rows, _POW10, _POW5_HI, _POW5_LO, out,
                                 out.view(np.uint64), slow_at, slow_start, slow_end)
    if status != OK:
        return None
    for k, s, e in zip(slow_at[:n_slow].tolist(), slow_start[:n_slow].tolist(),
                       slow_end[:n_slow].tolist()):
        x = float(data[s:e])
        if not math.isfinite(x):
            return None
        out[k] = x
    return out[:rows * n_cols].reshape(rows, n_cols)
