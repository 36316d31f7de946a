//! Exact reading of the plainly written decimals that fill sample files.
//!
//! Nearly every number in an `aoa.csv` is an angle as Rust, Python or a vendor tool prints a
//! double: an optional `-`, one to three integer digits, a point and up to eighteen fraction
//! digits, seventeen significant digits in all. [`parse_plain`] reads that shape without a
//! loop or a branch per digit, and hands every other shape (more digits, an exponent, `inf`,
//! `.5`, a number starting fewer than [`WINDOW`] bytes from the buffer's end) to
//! `fast_float2`, so the value and the length read are always `fast_float2::parse_partial`'s.
//!
//! ## The shape and its value
//! The fast path takes `[-]I.F` or `[-]I` with `I` 1–7 digits, `F` 1–18 digits and at most
//! 19 digits together, not followed by another digit or by `e`/`E`. Its value is
//! `w · 10^-k`, with `w` the digits of `I` and `F` read as one integer (`w < 10^19 < 2^64`)
//! and `k = |F|`.
//!
//! ## Digits eight at a time
//! Eight bytes are loaded as one little-endian word (the first byte lowest). A byte `x` is not
//! an ASCII digit exactly when the high bit of `x + 0x46` or of `x − 0x30` is set; computed
//! on the whole word, carries and borrows only move towards later bytes, so the lowest
//! flagged byte is exactly the first non-digit, and the number of leading digits is
//! `trailing_zeros / 8`. The first `n` digits become their value by shifting the word left by
//! `8·(8 − n)` bits (the dropped bytes leave zeros in front), then one multiply–add makes the
//! four pairs `10·a + b` and two more give `10⁶·p₀ + 10⁴·p₁ + 10²·p₂ + p₃`.
//!
//! ## Rounding `w · 10^-k` to the nearest double (Eisel–Lemire)
//! `10^-k = 5^-k · 2^-k`, and `5^-k` is held as the 128-bit integer
//! `T_k = ⌊2^(z+127) / 5^k⌋ + 1`, with `z` the bit length of `5^k`, so `T_k ∈ [2^127, 2^128)`.
//! With `w` shifted left until its top bit is set, the high word of `w · T_k` (adding in the
//! product with the low word of `T_k` only when the high word's low 9 bits are all ones)
//! holds the significand's 53 bits, one rounding bit and the bits below it, and the
//! significand is rounded half up on that bit. For exponents from −27 up, this truncated
//! product always decides the rounding correctly (D. Lemire, "Number parsing at a gigabyte
//! per second", 2021), so the fast path needs no slower fallback of its own. Half up is
//! ties to even here because no value of the fast path is a tie: a double's midpoint
//! `(2a + 1) · 2^(p−53)` in `[2^p, 2^(p+1))` equals `w · 10^-k` only if `2^(k+p−53)` is a
//! whole number, so `p ≥ 53 − k ≥ 35`, while the fast path's values are below `10^7 < 2^24`.
//! The binary exponent is
//! `⌊−k · log2 10⌋ + 63 + (top bit) − (leading zeros of w) + 1023`, with the logarithm as the
//! fixed-point product `(−k · 217 706) >> 16`.

/// Bytes the fast path may read from where the number starts: the sign, then words at the
/// integer (`start ≤ 1`) and at the fraction (`fraction ≤ 1 + 7 + 1`, words up to
/// `fraction + 24 = 33`).
const WINDOW: usize = 33;
/// 0x01 in every byte.
const ONES: u64 = 0x0101_0101_0101_0101;
/// The high bit of every byte.
const HIGH: u64 = 0x8080_8080_8080_8080;

/// `10^n` for the digit counts of the integer and the two fraction words.
const POW10: [u64; 9] = [
    1,
    10,
    100,
    1_000,
    10_000,
    100_000,
    1_000_000,
    10_000_000,
    100_000_000,
];

/// Fraction lengths the tables below cover: three words of digits (only 1..=18 are used; the
/// size lets the compiler see that a sum of three word counts is always in bounds).
const LENGTHS: usize = 25;

/// `T_k` for `k = 1..LENGTHS` as (high word, low word): `⌊2^(z+127) / 5^k⌋ + 1`, `z` the bit
/// length of `5^k` (see the module docs); entry 0 is unused. The quotient is computed as two
/// 64-bit digits: `2^(z+63) / 5^k`, then the remainder times `2^64` over `5^k`.
const FIVE_TO_MINUS_K: [(u64, u64); LENGTHS] = {
    let mut table = [(0u64, 0u64); LENGTHS];
    let mut k = 1;
    let mut five_k: u64 = 1;
    while k < LENGTHS {
        five_k *= 5;
        let z = 64 - five_k.leading_zeros();
        let dividend = 1u128 << (z + 63);
        let divisor = five_k as u128;
        let high = dividend / divisor;
        let low = ((dividend % divisor) << 64) / divisor;
        let t = ((high << 64) | low) + 1;
        table[k] = ((t >> 64) as u64, t as u64);
        k += 1;
    }
    table
};

/// The biased binary exponent of `2^63 · 10^-k` (before the product's top bit and `w`'s
/// leading zeros): `⌊−k · log2 10⌋ + 63 + 1023`, with `log2 10` as `217 706 / 2^16`.
const EXPONENT_OF_TEN_TO_MINUS_K: [i32; LENGTHS] = {
    let mut table = [0i32; LENGTHS];
    let mut k = 0;
    while k < LENGTHS {
        table[k] = ((-(k as i32) * (152_170 + 65_536)) >> 16) + 63 + 1023;
        k += 1;
    }
    table
};

/// The number written plainly at `bytes[i..]`, and the index just after it; `None` where no
/// number starts. The same value and end as `fast_float2::parse_partial` on `bytes[i..]`,
/// which reads every shape the fast path leaves.
#[inline(always)]
pub fn parse_plain(bytes: &[u8], i: usize) -> Option<(f64, usize)> {
    if let Some(window) = i
        .checked_add(WINDOW)
        .and_then(|end| bytes.get(i..end))
        .and_then(|w| <&[u8; WINDOW]>::try_from(w).ok())
        && let Some((value, len)) = fast(window)
    {
        return Some((value, i + len));
    }
    general(bytes, i)
}

/// Every shape the fast path leaves: `fast_float2`, kept out of line so that the fast path
/// stays a small function.
#[cold]
#[inline(never)]
fn general(bytes: &[u8], i: usize) -> Option<(f64, usize)> {
    match fast_float2::parse_partial::<f64, _>(bytes.get(i..)?) {
        Ok((value, len)) if len > 0 => Some((value, i + len)),
        _ => None,
    }
}

/// The eight bytes at `at` as a little-endian word.
#[inline(always)]
fn word(window: &[u8; WINDOW], at: usize) -> u64 {
    let mut bytes = [0u8; 8];
    bytes.copy_from_slice(&window[at..at + 8]);
    u64::from_le_bytes(bytes)
}

/// How many of the word's bytes are ASCII digits before the first that is not (8 if all).
#[inline(always)]
fn leading_digits(w: u64) -> usize {
    let flags = (w.wrapping_add(0x46 * ONES) | w.wrapping_sub(0x30 * ONES)) & HIGH;
    (flags.trailing_zeros() / 8) as usize
}

/// The value of the word's first `n` (0..=8) bytes, which are digits.
#[inline(always)]
fn digits_value(w: u64, n: usize) -> u64 {
    let digits = w.wrapping_sub(0x30 * ONES);
    let Some(v) = digits.checked_shl(8 * (8 - n as u32)) else {
        return 0;
    };
    let pairs = v.wrapping_mul(10).wrapping_add(v >> 8);
    let low = (pairs & 0x0000_00FF_0000_00FF).wrapping_mul(100 + (1_000_000 << 32));
    let high = ((pairs >> 16) & 0x0000_00FF_0000_00FF).wrapping_mul(1 + (10_000 << 32));
    low.wrapping_add(high) >> 32
}

/// The fast path on the bytes from the number's start: the value and its length, or `None`
/// for a shape it leaves to the general reader.
#[inline(always)]
fn fast(window: &[u8; WINDOW]) -> Option<(f64, usize)> {
    let negative = window[0] == b'-';
    let start = usize::from(negative);
    let int_word = word(window, start);
    let int_len = leading_digits(int_word);
    if int_len == 0 || int_len == 8 {
        return None;
    }
    let int = digits_value(int_word, int_len);
    let after_int = start + int_len;
    let with_sign = |v: f64| f64::from_bits(v.to_bits() | (u64::from(negative) << 63));
    if window[after_int] != b'.' {
        if window[after_int] | 0x20 == b'e' {
            return None;
        }
        return Some((with_sign(int as f64), after_int));
    }
    let fraction = after_int + 1;
    let first = word(window, fraction);
    let second = word(window, fraction + 8);
    let first_len = leading_digits(first);
    let second_len = if first_len == 8 {
        leading_digits(second)
    } else {
        0
    };
    // Values below 1 take a seventeenth or eighteenth fraction digit (`0.` and 17 digits).
    let third = word(window, fraction + 16);
    let third_len = if second_len == 8 {
        leading_digits(third)
    } else {
        0
    };
    let fraction_len = first_len + second_len + third_len;
    if fraction_len == 0 || int_len + fraction_len > 19 {
        return None;
    }
    // Each count stopped at a byte that is not a digit (three full words, 24 digits, were
    // refused above), so the number ends here unless an exponent follows.
    let end = fraction + fraction_len;
    if window[end] | 0x20 == b'e' {
        return None;
    }
    let w = ((int * POW10[first_len] + digits_value(first, first_len)) * POW10[second_len]
        + digits_value(second, second_len))
        * POW10[third_len]
        + digits_value(third, third_len);
    let value = if w == 0 {
        0.0
    } else {
        eisel_lemire(w, fraction_len)
    };
    Some((with_sign(value), end))
}

/// `w · 10^-k` rounded to the nearest double for `w > 0`, `1 ≤ k ≤ 18` (the most a fraction of
/// the fast path has: 19 digits with at least one before the point; `k < LENGTHS` keeps the
/// tables in bounds) and `w · 10^-k < 2^35`, below which no such value is a tie (module docs).
#[inline(always)]
fn eisel_lemire(w: u64, k: usize) -> f64 {
    const EXPLICIT_BITS: i32 = 52;
    // The product's bits below the significand and its rounding bit.
    const BELOW: u64 = u64::MAX >> (EXPLICIT_BITS + 3);
    let leading_zeros = w.leading_zeros();
    let w = w << leading_zeros;
    let (t_high, t_low) = FIVE_TO_MINUS_K[k];
    let product = u128::from(w) * u128::from(t_high);
    let (mut low, mut high) = (product as u64, (product >> 64) as u64);
    if high & BELOW == BELOW {
        let carry_in = ((u128::from(w) * u128::from(t_low)) >> 64) as u64;
        low = low.wrapping_add(carry_in);
        if carry_in > low {
            high += 1;
        }
    }
    let top_bit = (high >> 63) as i32;
    let shift = top_bit + 64 - EXPLICIT_BITS - 3;
    let mut significand = high >> shift;
    let mut exponent = EXPONENT_OF_TEN_TO_MINUS_K[k] + top_bit - leading_zeros as i32;
    significand += significand & 1;
    significand >>= 1;
    if significand >= 2 << EXPLICIT_BITS {
        significand = 1 << EXPLICIT_BITS;
        exponent += 1;
    }
    significand &= !(1 << EXPLICIT_BITS);
    f64::from_bits(significand | ((exponent as u64) << EXPLICIT_BITS))
}

#[cfg(test)]
mod tests {
    use super::{EXPONENT_OF_TEN_TO_MINUS_K, FIVE_TO_MINUS_K, WINDOW, fast, parse_plain};

    /// What `parse_plain` must give: `fast_float2`'s reading, which `str::parse` confirms.
    fn expected(bytes: &[u8]) -> Option<(f64, usize)> {
        match fast_float2::parse_partial::<f64, _>(bytes) {
            Ok((v, len)) if len > 0 => Some((v, len)),
            _ => None,
        }
    }

    /// Checks `text` followed by a comma and filler, and `text` at the very end of a buffer;
    /// returns whether the fast path itself read it.
    fn check(text: &str) -> bool {
        let mut bytes = text.as_bytes().to_vec();
        bytes.extend_from_slice(b",S001,S001-P01,12.5,-3.25\n0123456789012345678901234567890");
        let got = parse_plain(&bytes, 0);
        let want = expected(&bytes);
        assert_eq!(
            got.map(|(v, n)| (v.to_bits(), n)),
            want.map(|(v, n)| (v.to_bits(), n)),
            "{text:?}: {got:?} against {want:?}"
        );
        if let Some((v, n)) = got
            && let Ok(exact) = text[..n].parse::<f64>()
        {
            assert_eq!(v.to_bits(), exact.to_bits(), "{text:?} against str::parse");
        }
        let at_end = parse_plain(text.as_bytes(), 0).map(|(v, n)| (v.to_bits(), n));
        let want_end = expected(text.as_bytes()).map(|(v, n)| (v.to_bits(), n));
        assert_eq!(at_end, want_end, "{text:?} at a buffer's end");
        let window: Option<&[u8; WINDOW]> = bytes.get(..WINDOW).and_then(|w| w.try_into().ok());
        window.and_then(fast).is_some()
    }

    /// A xorshift generator, so that every run checks the same cases.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            self.0
        }
    }

    #[test]
    fn the_table_holds_five_to_minus_k_rounded_up_in_128_bits() {
        // 1/5 = 0.00110011…b and 1/25 = 0.0000101000111101…b, and 5^-16's and 5^-18's known digits.
        assert_eq!(
            FIVE_TO_MINUS_K[1],
            (0xcccc_cccc_cccc_cccc, 0xcccc_cccc_cccc_cccd)
        );
        assert_eq!(
            FIVE_TO_MINUS_K[2],
            (0xa3d7_0a3d_70a3_d70a, 0x3d70_a3d7_0a3d_70a4)
        );
        assert_eq!(
            FIVE_TO_MINUS_K[16],
            (0xe695_94be_c44d_e15b, 0x4c2e_be68_7989_a9b4)
        );
        assert_eq!(
            FIVE_TO_MINUS_K[18],
            (0x9392_ee8e_921d_5d07, 0x3aff_322e_6243_9fd0)
        );
        for (i, &(high, _)) in FIVE_TO_MINUS_K.iter().enumerate().skip(1) {
            assert!(high >> 63 == 1, "entry {i} is not normalised");
        }
        // The table less 63 and the bias is ⌊log2 10^-k⌋ (for k ≤ 18, −k·log2 10 is at least
        // 0.034 from a whole number, at k = 3, so the floating-point logarithm decides it).
        for (k, &biased) in EXPONENT_OF_TEN_TO_MINUS_K
            .iter()
            .enumerate()
            .take(19)
            .skip(1)
        {
            let e = biased - 63 - 1023;
            let lg = -(k as f64) * 10f64.log2();
            assert_eq!(f64::from(e), lg.floor(), "k = {k}");
        }
    }

    #[test]
    fn printed_doubles_read_back_exactly_and_mostly_on_the_fast_path() {
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
        let (mut fast_count, mut fast_angles) = (0, 0);
        let n = 200_000;
        for _ in 0..n {
            let r = rng.next();
            let exponent = (r % 24) as i32 - 12;
            let unit = (rng.next() >> 11) as f64 / (1u64 << 53) as f64;
            let sign = if r & (1 << 40) != 0 { -1.0 } else { 1.0 };
            let v = sign * unit * 10f64.powi(exponent);
            if check(&format!("{v}")) {
                fast_count += 1;
            }
            // Angles as the simulator writes them, in degrees.
            let angle = (rng.next() >> 11) as f64 / (1u64 << 53) as f64 * 360.0 - 180.0;
            if check(&format!("{angle}")) {
                fast_angles += 1;
            }
        }
        // Magnitudes below 10^-2, or of 10^7 and above, have too many digits for it.
        assert!(
            fast_count > n * 3 / 10,
            "only {fast_count} of {n} on the fast path"
        );
        assert!(
            fast_angles > n * 99 / 100,
            "only {fast_angles} of {n} angles on the fast path"
        );
    }

    #[test]
    fn random_digit_strings_read_as_fast_float2_reads_them() {
        let mut rng = Rng(0x2545_F491_4F6C_DD1D);
        for _ in 0..200_000 {
            let digits = (rng.next() % 24) as usize + 1;
            let point = (rng.next() % (digits as u64 + 2)) as usize;
            let mut text = String::new();
            if rng.next() & 1 == 0 {
                text.push('-');
            }
            let mut pool = rng.next();
            for k in 0..digits {
                if k == point && k > 0 {
                    text.push('.');
                }
                text.push(char::from(b'0' + (pool % 10) as u8));
                pool /= 10;
                if pool == 0 {
                    pool = rng.next();
                }
            }
            check(&text);
        }
    }

    #[test]
    fn ties_and_carries_round_as_the_standard_reader_does() {
        // Exact midpoints between doubles above 2^53 (to even, both ways), and significands
        // that round up into the next power of two.
        let mut rng = Rng(7);
        for _ in 0..50_000 {
            let base = (1u64 << 53) + (rng.next() % (1 << 40));
            check(&format!("{}.5", base / 2));
            check(&format!("{base}.0"));
            check(&format!("{}.25", base / 4));
        }
        for text in [
            "9007199254740993",
            "9007199254740993.0",
            "18014398509481986.0",
            "1.00000000000000011102230246251565",
            "99999999.99999999999",
            "4503599627370495.5",
            "4503599627370496.5",
        ] {
            check(text);
        }
        // The carry into the next power of two, and short ones, on the fast path itself (the
        // ties above have eight or more integer digits and go to the general reader: the
        // fast path's values are too small to be ties, see the module docs).
        for text in [
            "9.9999999999999999",
            "0.99999999999999999",
            "1.0000000000000002",
            "0.30000000000000004",
            "3.1415926535897931",
            "1.7976931348623157",
            "2.2250738585072014",
            "9999999.999999999999",
        ] {
            assert!(check(text), "{text} left the fast path");
        }
    }

    #[test]
    fn other_shapes_go_to_the_general_reader_with_the_same_result() {
        for text in [
            "1",
            "0",
            "-0",
            "0.0",
            "-0.0",
            "5.",
            ".5",
            "-",
            "+1.5",
            "1e5",
            "1.5e3",
            "1.5E-2",
            "1.5e",
            "12.5.3",
            "nan",
            "inf",
            "-infinity",
            "00000001.5",
            "12345678.5",
            "1234567.123456789012",
            "0.0000000000000000001",
            "12,5",
            "1x",
            "",
            "--1",
            "- 1",
        ] {
            check(text);
        }
        // The fast path itself on the commonest shapes.
        assert!(check("-12.248077323636938"));
        assert!(check("29.146054191972652"));
        assert!(check("3.1415926535897931"));
        assert!(check("42"));
        assert!(check("0.012345678901234567"));
        assert!(check("-0.98765432109876543"));
        assert!(!check("1e5"));
        assert!(!check("12345678.5"));
    }

    #[test]
    fn numbers_near_a_buffers_end_are_read_whole() {
        // A window that ends exactly at the buffer's end is read by the fast path; one byte
        // less and the general reader takes the number; both as `fast_float2` reads it.
        let fillers: [&[u8]; 2] = [
            b",S001,S001-P01,1.5,2.5\n,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,",
            b"\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n",
        ];
        for number in [
            "29.146054191972652",
            "-12.248077323636938",
            "-0.98765432109876543",
            "7",
        ] {
            for filler in fillers {
                let mut bytes = number.as_bytes().to_vec();
                bytes.extend_from_slice(&filler[..WINDOW - number.len()]);
                let window: &[u8; WINDOW] = bytes.as_slice().try_into().unwrap();
                assert!(fast(window).is_some(), "{number:?} left the fast path");
                for cut in 0..=bytes.len() {
                    let got = parse_plain(&bytes[..cut], 0).map(|(v, n)| (v.to_bits(), n));
                    let want = expected(&bytes[..cut]).map(|(v, n)| (v.to_bits(), n));
                    assert_eq!(got, want, "{number:?} cut at {cut}");
                }
            }
        }
        // Numbers in the middle of a line, cut anywhere.
        let line = b"S000,S000-P00,29.146054191972652,-12.248077323636938\n";
        for cut in 14..line.len() {
            let bytes = &line[..cut];
            for start in [14, 33] {
                if start < bytes.len() {
                    let got = parse_plain(bytes, start).map(|(v, n)| (v.to_bits(), n));
                    let want = expected(&bytes[start..]).map(|(v, n)| (v.to_bits(), start + n));
                    assert_eq!(got, want, "cut at {cut}, number at {start}");
                }
            }
        }
        assert_eq!(parse_plain(b"12.5", 9), None);
        assert_eq!(parse_plain(b"12.5", usize::MAX), None);
    }

    #[test]
    fn every_byte_after_a_number_ends_it_as_fast_float2_says() {
        // After the integer and after the fraction, each of the 256 byte values: a digit
        // extends the number, `e`/`E` may start an exponent, a point ends the fraction, and
        // every other byte (0x2F and 0x3A next to the digits, bytes above 0x7F, CR, LF,
        // space) ends the number.
        for head in [&b"12"[..], b"-12.5", b"3.1415926535897931", b"0.5"] {
            for byte in 0..=255u8 {
                let mut bytes = head.to_vec();
                bytes.push(byte);
                bytes.extend_from_slice(b"5,S001,S001-P01,1.5,2.5\n0123456789012345678901");
                let got = parse_plain(&bytes, 0).map(|(v, n)| (v.to_bits(), n));
                let want = expected(&bytes).map(|(v, n)| (v.to_bits(), n));
                assert_eq!(got, want, "{head:?} then byte {byte:#04x}");
            }
        }
    }
}
