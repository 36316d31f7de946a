//! Fast, exact parsing of plain decimal numbers (`-12.248077323636938`), the form of nearly
//! every number in an AOA log; anything else is left to the standard library.
//!
//! [`parse_f64`] returns bit for bit what `str::parse::<f64>` returns, for every input. A
//! text of the form `[+-]digits[.digits]` with at most 19 significant digits is the exact
//! rational `x = ±w / 10ᵏ` (`w < 10¹⁹ < 2⁶⁴` the digits as an integer, `k` the number of
//! digits after the point); the job is to round it to the nearest `f64` (ties to even), as
//! the standard library does:
//!
//! - `w < 2⁵³` and `k ≤ 22` (Clinger's fast path): `w` and `10ᵏ` are both exact `f64`s, and
//!   one IEEE division rounds their quotient correctly.
//! - `k ≤ 27` otherwise (17–19 digits: the shortest text of a random `f64`): write
//!   `10ᵏ = 5ᵏ · 2ᵏ`; the power of two only moves the exponent, so `x = w / 5ᵏ · 2⁻ᵏ`. With
//!   `R = ⌊2^(127+b) / 5ᵏ⌋` (`b` the bit length of `5ᵏ`, so `2¹²⁷ < R < 2¹²⁸`) and `w`
//!   shifted left until its top bit is set, the top 128 bits `h` of the 192-bit product
//!   `w · R` hold the quotient to within 2 units of the last place (`R` and the product are
//!   truncated, each losing less than one unit), 4 after `h` is shifted to bring its top
//!   bit to bit 127. The top 53 bits of `h` are the mantissa; the 75 bits below decide the
//!   rounding. Only when they lie within 8 units of one half (where the error could change
//!   the decision, and where exact ties live) is the answer left to the standard library;
//!   otherwise rounding up when they exceed one half is exact. A carry from the tail into the
//!   mantissa cannot change the result: both sides of it round to the same `f64`.
//! - everything else (exponents, `inf`, `nan`, more than 19 digits, `k > 27`, stray
//!   characters): `str::parse`, which also gives the error.
//!
//! The quotients are normal `f64`s (between 10⁻²⁷ and 10¹⁹), so there is no subnormal or
//! overflow case. Tests compare both paths bit for bit on millions of texts.

/// `10ᵏ` for Clinger's fast path (all exact in `f64`).
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// The largest `k` of the reciprocal path (`5²⁷ < 2⁶³`).
const MAX_K: usize = 27;

/// `(R, b)` for `k = 0..=27`: `R = ⌊2^(127+b) / 5ᵏ⌋`, `b` the bit length of `5ᵏ`.
const RECIPROCALS: [(u128, u32); MAX_K + 1] = reciprocals();

const fn reciprocals() -> [(u128, u32); MAX_K + 1] {
    let mut table = [(0u128, 0u32); MAX_K + 1];
    let mut k = 1;
    while k <= MAX_K {
        let d = 5u64.pow(k as u32);
        let b = 64 - d.leading_zeros();
        // Long division of 2^(127 + b) (three 64-bit limbs, high first) by d.
        let shift = 127 + b; // 130..=190
        let mut limbs = [0u64; 3];
        limbs[2 - (shift / 64) as usize] = 1u64 << (shift % 64);
        let mut rem: u128 = 0;
        let mut quotient = [0u64; 3];
        let mut i = 0;
        while i < 3 {
            let cur = (rem << 64) | limbs[i] as u128;
            quotient[i] = (cur / d as u128) as u64;
            rem = cur % d as u128;
            i += 1;
        }
        table[k] = (((quotient[1] as u128) << 64) | quotient[2] as u128, b);
        k += 1;
    }
    table
}

/// `text.parse::<f64>()` (same value, same errors), fast for plain decimals (module docs).
pub(crate) fn parse_f64(text: &str) -> Result<f64, std::num::ParseFloatError> {
    match plain_decimal(text.as_bytes()) {
        Some(v) => Ok(v),
        None => text.parse::<f64>(),
    }
}

/// The value of a plain decimal, or `None` to leave it to `str::parse`.
#[inline]
fn plain_decimal(bytes: &[u8]) -> Option<f64> {
    let (negative, digits) = match bytes.first()? {
        b'-' => (true, &bytes[1..]),
        b'+' => (false, &bytes[1..]),
        _ => (false, bytes),
    };
    let mut w: u64 = 0;
    let mut significant = 0usize;
    let mut any_digit = false;
    let mut k = 0usize;
    let mut after_point = false;
    for &c in digits {
        match c {
            b'0'..=b'9' => {
                any_digit = true;
                if w != 0 || c != b'0' {
                    significant += 1;
                    if significant > 19 {
                        return None;
                    }
                }
                w = w * 10 + u64::from(c - b'0');
                k += usize::from(after_point);
            }
            b'.' if !after_point => after_point = true,
            _ => return None,
        }
    }
    if !any_digit {
        return None;
    }
    let magnitude = magnitude(w, k)?;
    Some(if negative { -magnitude } else { magnitude })
}

/// `w / 10ᵏ` correctly rounded, or `None` where this cannot be sure (module docs).
#[inline]
fn magnitude(w: u64, k: usize) -> Option<f64> {
    if w == 0 {
        return Some(0.0);
    }
    if w < 1 << 53 && k < POW10.len() {
        return Some(w as f64 / POW10[k]);
    }
    if k == 0 || k > MAX_K {
        return None;
    }
    let (r, b) = RECIPROCALS[k];
    let lz = w.leading_zeros();
    let wn = u128::from(w << lz);
    // The top 128 bits of wn · r (192 bits).
    let high = wn * (r >> 64) + ((wn * (r & u128::from(u64::MAX))) >> 64);
    // high ≥ 2^126; bring its top bit to bit 127.
    let norm = u32::from(high >> 127 == 0);
    let h = high << norm;
    let tail = h & ((1u128 << 75) - 1);
    let half = 1u128 << 74;
    if tail.abs_diff(half) <= 8 {
        return None;
    }
    let mut mantissa = (h >> 75) as u64;
    // x = h · 2^(64 − norm − lz − 127 − b) · 2^(−k), and h ≈ mantissa · 2^75.
    let mut exponent = 75 + 64 - i64::from(norm) - i64::from(lz) - 127 - i64::from(b) - k as i64;
    if tail > half {
        mantissa += 1;
        if mantissa == 1 << 53 {
            mantissa >>= 1;
            exponent += 1;
        }
    }
    // mantissa ∈ [2^52, 2^53): the value is 1.f · 2^(exponent + 52).
    let biased = exponent + 52 + 1023;
    if !(1..2047).contains(&biased) {
        return None;
    }
    Some(f64::from_bits(
        ((biased as u64) << 52) | (mantissa & ((1 << 52) - 1)),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(text: &str) {
        let fast = parse_f64(text);
        let std = text.parse::<f64>();
        match (&fast, &std) {
            (Ok(a), Ok(b)) => assert_eq!(a.to_bits(), b.to_bits(), "{text}: {a} vs {b}"),
            (Err(_), Err(_)) => {}
            _ => panic!("{text}: {fast:?} vs {std:?}"),
        }
    }

    /// A small deterministic generator (splitmix64).
    struct Mix(u64);
    impl Mix {
        fn next(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^ (z >> 31)
        }
    }

    #[test]
    fn the_reciprocals_are_the_floors() {
        for (k, &(r, b)) in RECIPROCALS.iter().enumerate().skip(1) {
            let d = 5u128.pow(k as u32);
            assert_eq!(128 - d.leading_zeros(), b);
            assert!(r >> 127 == 1, "k = {k}");
            // r · d ≤ 2^(127+b) < (r + 1) · d, checked in 256-bit arithmetic via limbs.
            let (lo, hi) = mul_128_by_64(r, d as u64);
            let shift = 127 + b;
            let target_hi = 1u128 << (shift - 128);
            assert!(hi < target_hi || (hi == target_hi && lo == 0), "k = {k}");
            let (lo2, hi2) = mul_128_by_64(r + 1, d as u64);
            assert!(hi2 > target_hi || (hi2 == target_hi && lo2 > 0), "k = {k} {lo2}");
        }
    }

    /// `a · b` as (low 128 bits, high bits).
    fn mul_128_by_64(a: u128, b: u64) -> (u128, u128) {
        let lo = (a & u128::from(u64::MAX)) * u128::from(b);
        let hi = (a >> 64) * u128::from(b) + (lo >> 64);
        ((hi << 64) | (lo & u128::from(u64::MAX)), hi >> 64)
    }

    #[test]
    fn shortest_texts_of_random_doubles_parse_as_the_standard_library() {
        let mut rng = Mix(7);
        for i in 0..400_000 {
            // Angles in degrees and radians, times, and raw bit patterns.
            let u = (rng.next() >> 11) as f64 / (1u64 << 53) as f64;
            let v = match i % 4 {
                0 => (u - 0.5) * 360.0,
                1 => (u - 0.5) * 2.0 * std::f64::consts::PI,
                2 => u * 1e6,
                _ => f64::from_bits(rng.next()),
            };
            check(&format!("{v}"));
            check(&format!("{v:.6}"));
        }
    }

    #[test]
    fn random_digit_strings_parse_as_the_standard_library() {
        let mut rng = Mix(11);
        for _ in 0..1_000_000 {
            let digits = 1 + (rng.next() % 21) as usize;
            let mut text = String::new();
            if rng.next() % 2 == 0 {
                text.push('-');
            }
            let point = (rng.next() % (digits as u64 + 1)) as usize;
            for d in 0..digits {
                if d == point {
                    text.push('.');
                }
                // Runs of 9s and 0s make carries and ties likely.
                let c = match rng.next() % 4 {
                    0 => 0,
                    1 => 9,
                    _ => rng.next() % 10,
                };
                text.push(char::from(b'0' + c as u8));
            }
            check(&text);
        }
    }

    #[test]
    fn ties_and_near_ties_parse_as_the_standard_library() {
        // Exact halfway points between neighbouring doubles, written in full, and their
        // neighbours one unit in the last digit away.
        let mut rng = Mix(3);
        for _ in 0..50_000 {
            let m = (1u64 << 53) | (rng.next() >> 11);
            for e in 1..=6u32 {
                // m · 2^-e has a finite decimal expansion with e digits after the point.
                let int = m >> e;
                let frac = m & ((1 << e) - 1);
                let scaled = frac as u128 * 5u128.pow(e);
                let text = format!("{int}.{scaled:0width$}", width = e as usize);
                check(&text);
            }
            // An odd multiple of one half ulp of a large integer.
            let big = (m << 1) | 1;
            check(&format!("{big}"));
            check(&format!("{}.5", m >> 1));
        }
    }

    #[test]
    fn edge_forms_parse_as_the_standard_library() {
        for text in [
            "0", "-0", "+0", "0.0", "-0.0", ".5", "5.", "-.5", "+.5", ".", "-", "+", "", "1e5",
            "1E-3", "inf", "-inf", "NaN", "nan", "1.2.3", "1,5", " 1", "1 ", "--1", "+-1",
            "9007199254740993", "9007199254740992.5", "18446744073709551615",
            "18446744073709551616", "99999999999999999999", "0.000000000000000000000000001",
            "1.0000000000000000000000000001", "00000000000000000000000012.5",
            "12.500000000000000000000000000", "179.99999999999999999", "-90.000000000000000001",
        ] {
            check(text);
        }
    }
}
