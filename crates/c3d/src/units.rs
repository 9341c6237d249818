//! Units of point channels: markers in `POINT:UNITS`, and the model outputs that lab
//! software stores as points (`POINT:ANGLES`, `FORCES`, `MOMENTS`, `POWERS` label lists with
//! `ANGLE_UNITS`, `FORCE_UNITS`, `MOMENT_UNITS`, `POWER_UNITS`), converted to SI.

/// What a point channel holds, from the label lists of the `POINT` group.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum PointKind {
    /// A marker or any other position (joint centres, virtual markers): `POINT:UNITS`.
    Marker,
    /// Angles (`POINT:ANGLES`, `POINT:ANGLE_UNITS`, usually degrees): read in rad.
    Angle,
    /// Forces (`POINT:FORCES`, `POINT:FORCE_UNITS`): read in N (or N/kg).
    Force,
    /// Moments (`POINT:MOMENTS`, `POINT:MOMENT_UNITS`, usually N mm): read in N m (or
    /// N m/kg).
    Moment,
    /// Powers (`POINT:POWERS`, `POINT:POWER_UNITS`): read in W (or W/kg).
    Power,
}

impl PointKind {
    /// Every kind.
    pub const ALL: [PointKind; 5] = [
        PointKind::Marker,
        PointKind::Angle,
        PointKind::Force,
        PointKind::Moment,
        PointKind::Power,
    ];

    /// The `POINT` parameter listing the labels of this kind (`None` for markers).
    pub fn list_parameter(self) -> Option<&'static str> {
        match self {
            PointKind::Marker => None,
            PointKind::Angle => Some("ANGLES"),
            PointKind::Force => Some("FORCES"),
            PointKind::Moment => Some("MOMENTS"),
            PointKind::Power => Some("POWERS"),
        }
    }

    /// The `POINT` parameter giving the units of this kind.
    pub fn units_parameter(self) -> &'static str {
        match self {
            PointKind::Marker => "UNITS",
            PointKind::Angle => "ANGLE_UNITS",
            PointKind::Force => "FORCE_UNITS",
            PointKind::Moment => "MOMENT_UNITS",
            PointKind::Power => "POWER_UNITS",
        }
    }

    /// The unit the writer stores this kind in when the file names none: `mm`, `deg`, `N`,
    /// `Nmm`, `W` (what lab software writes).
    pub fn default_file_unit(self) -> &'static str {
        match self {
            PointKind::Marker => "mm",
            PointKind::Angle => "deg",
            PointKind::Force => "N",
            PointKind::Moment => "Nmm",
            PointKind::Power => "W",
        }
    }

    /// The kind's name (`"marker"`, `"angle"`, `"force"`, `"moment"`, `"power"`).
    pub fn as_str(self) -> &'static str {
        match self {
            PointKind::Marker => "marker",
            PointKind::Angle => "angle",
            PointKind::Force => "force",
            PointKind::Moment => "moment",
            PointKind::Power => "power",
        }
    }
}

/// A length unit's size in metres: `mm`, `cm`, `dm`, `m`, `in`, `ft` and their long names
/// (`millimeters`, `metres`, Peak's truncated `mete` …), case-insensitive.
pub fn length_factor(unit: &str) -> Option<f64> {
    let u = unit.trim().to_ascii_lowercase();
    let u = u.as_str();
    Some(match u {
        "mm" | "millimeter" | "millimeters" | "millimetre" | "millimetres" | "milli" => 1e-3,
        "cm" | "centimeter" | "centimeters" | "centimetre" | "centimetres" => 1e-2,
        "dm" | "decimeter" | "decimeters" | "decimetre" | "decimetres" => 1e-1,
        "m" | "me" | "met" | "mete" | "meter" | "meters" | "metre" | "metres" => 1.0,
        "in" | "inch" | "inches" => 0.0254,
        "ft" | "foot" | "feet" => 0.3048,
        _ => return None,
    })
}

/// Splits a trailing `/kg` (per body mass) off a unit.
fn per_kg(unit: &str) -> (&str, bool) {
    let t = unit.trim();
    match t
        .to_ascii_lowercase()
        .strip_suffix("/kg")
        .map(|s| s.trim_end().len())
    {
        Some(n) => (&t[..n], true),
        None => (t, false),
    }
}

/// The factor from a file unit of `kind` to SI and the SI unit's name, e.g. `("Nmm",
/// Moment)` → `(1e-3, "N m")`, `("deg", Angle)` → `(π/180, "rad")`. `None` when the unit is
/// not recognised.
pub fn si_factor(kind: PointKind, unit: &str) -> Option<(f64, String)> {
    let (base, kg) = per_kg(unit);
    let b = base
        .trim()
        .to_ascii_lowercase()
        .replace([' ', '.', '*', '·'], "");
    let (f, si) = match kind {
        PointKind::Marker => (length_factor(&b)?, "m"),
        PointKind::Angle => match b.as_str() {
            "deg" | "degree" | "degrees" | "°" => (std::f64::consts::PI / 180.0, "rad"),
            "rad" | "radian" | "radians" => (1.0, "rad"),
            _ => return None,
        },
        PointKind::Force => match b.as_str() {
            "n" | "newton" | "newtons" => (1.0, "N"),
            "kn" => (1e3, "N"),
            _ => return None,
        },
        PointKind::Moment => {
            let l = b
                .strip_prefix("n")
                .filter(|r| !r.is_empty())
                .and_then(length_factor)?;
            (l, "N m")
        }
        PointKind::Power => match b.as_str() {
            "w" | "watt" | "watts" => (1.0, "W"),
            "mw" => (1e-3, "W"),
            "kw" => (1e3, "W"),
            _ => return None,
        },
    };
    Some((
        f,
        if kg {
            format!("{si}/kg")
        } else {
            si.to_string()
        },
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_convert_to_si() {
        assert_eq!(si_factor(PointKind::Marker, "mm"), Some((1e-3, "m".into())));
        assert_eq!(
            si_factor(PointKind::Marker, "mete"),
            Some((1.0, "m".into()))
        );
        assert_eq!(
            si_factor(PointKind::Moment, "Nmm/kg"),
            Some((1e-3, "N m/kg".into()))
        );
        assert_eq!(
            si_factor(PointKind::Moment, "N.m"),
            Some((1.0, "N m".into()))
        );
        assert_eq!(si_factor(PointKind::Power, "W"), Some((1.0, "W".into())));
        assert_eq!(
            si_factor(PointKind::Angle, "deg"),
            Some((std::f64::consts::PI / 180.0, "rad".into()))
        );
        assert_eq!(si_factor(PointKind::Marker, "furlong"), None);
        assert_eq!(si_factor(PointKind::Moment, "N"), None);
    }
}
