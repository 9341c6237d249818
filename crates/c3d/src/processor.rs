//! The three number formats of C3D files (C3D user guide, "Processor types"): Intel
//! (little-endian, IEEE floats), DEC (little-endian integers, VAX F floats) and MIPS
//! (big-endian, IEEE floats).

/// The processor type of a file, from byte 4 of the parameter section (83 + n).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Processor {
    /// Intel (code 84): little-endian integers and IEEE 754 floats.
    Intel,
    /// DEC (code 85): little-endian integers and VAX F floats.
    Dec,
    /// MIPS / SGI (code 86): big-endian integers and IEEE 754 floats.
    Mips,
}

impl Processor {
    /// The processor of type byte `code` (84, 85 or 86).
    pub fn from_code(code: u8) -> Option<Processor> {
        match code {
            84 => Some(Processor::Intel),
            85 => Some(Processor::Dec),
            86 => Some(Processor::Mips),
            _ => None,
        }
    }

    /// The type byte (84, 85 or 86).
    pub fn code(self) -> u8 {
        match self {
            Processor::Intel => 84,
            Processor::Dec => 85,
            Processor::Mips => 86,
        }
    }

    /// Its name: `"Intel"`, `"DEC"` or `"MIPS"`.
    pub fn name(self) -> &'static str {
        match self {
            Processor::Intel => "Intel",
            Processor::Dec => "DEC",
            Processor::Mips => "MIPS",
        }
    }

    /// A signed 16-bit integer.
    #[inline(always)]
    pub fn i16(self, b: [u8; 2]) -> i16 {
        match self {
            Processor::Mips => i16::from_be_bytes(b),
            _ => i16::from_le_bytes(b),
        }
    }

    /// An unsigned 16-bit integer.
    #[inline(always)]
    pub fn u16(self, b: [u8; 2]) -> u16 {
        self.i16(b) as u16
    }

    /// A 32-bit float, as a double (exactly: every VAX F value is a double).
    #[inline(always)]
    pub fn f32(self, b: [u8; 4]) -> f64 {
        match self {
            Processor::Intel => f64::from(f32::from_le_bytes(b)),
            Processor::Mips => f64::from(f32::from_be_bytes(b)),
            Processor::Dec => vax_f(b),
        }
    }

    /// A 32-bit float rounded to `f32` (exact for Intel and MIPS, and for DEC values in the
    /// range of normal IEEE floats).
    #[inline(always)]
    pub fn f32_single(self, b: [u8; 4]) -> f32 {
        match self {
            Processor::Intel => f32::from_le_bytes(b),
            Processor::Mips => f32::from_be_bytes(b),
            Processor::Dec => vax_f(b) as f32,
        }
    }
}

/// A VAX F float: its two 16-bit halves are stored little-endian with the sign and exponent
/// in the first half; the value is `(0.5 + f/2²⁴) × 2^(e−128)`, i.e. the IEEE single of the
/// half-swapped bits divided by 4 (C3D user guide, "DEC floating point"). Exponent 0 is zero
/// (the reserved operand, sign 1 and exponent 0, is read as zero too).
#[inline(always)]
pub fn vax_f(b: [u8; 4]) -> f64 {
    let bits = u32::from_le_bytes([b[2], b[3], b[0], b[1]]);
    let exp = (bits >> 23) & 0xFF;
    if exp == 0 {
        return 0.0;
    }
    let sign = u64::from(bits >> 31);
    let frac = u64::from(bits & 0x7F_FFFF);
    // 1.f × 2^(e − 129) as a double: biased exponent e − 129 + 1023.
    let dexp = u64::from(exp) + 1023 - 129;
    f64::from_bits((sign << 63) | (dexp << 52) | (frac << 29))
}

/// The VAX F bytes of `x` (for tests and for writing DEC files in tests); `x` is rounded to
/// single precision; values outside the VAX range saturate, NaN becomes 0.
pub fn to_vax_f(x: f32) -> [u8; 4] {
    if x == 0.0 || x.is_nan() {
        return [0; 4];
    }
    let v = f64::from(x) * 4.0;
    let y = v as f32;
    let mut bits = y.to_bits();
    if !y.is_finite() {
        bits = (bits & 0x8000_0000) | 0x7FFF_FFFF;
    }
    let le = bits.to_le_bytes();
    [le[2], le[3], le[0], le[1]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vax_round_trips_and_is_ieee_over_four() {
        for &x in &[1.0f32, -1.0, 0.5, 1234.5678, -0.001, 3.0e30, 1.0e-30] {
            let b = to_vax_f(x);
            assert_eq!(vax_f(b), f64::from(x), "{x}");
        }
        // The spec's example: 1.0 is stored as 0x4080 0x0000 (halves swapped).
        assert_eq!(to_vax_f(1.0), [0x80, 0x40, 0, 0]);
        assert_eq!(vax_f([0, 0, 0, 0]), 0.0);
    }
}
