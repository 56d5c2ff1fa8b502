//! The value parsers of the `fire` subcommands' flags: each error is the reason clap prints
//! after naming the flag and the value.

use firetrack_sim::fire::fuel::{FuelModel, MAX_MOISTURE};
use firetrack_sim::fire::geojson::{GeoOrigin, Geodetic};
use firetrack_sim::fire::spread::{Ignition, WindSegment};
use firetrack_sim::plot::{self, Bounds};

fn number(what: &str, text: &str) -> Result<f64, String> {
    text.trim()
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| format!("{what} `{}` is not a finite number", text.trim()))
}

pub(super) fn parse_positive(text: &str) -> Result<f64, String> {
    let v = number("value", text)?;
    if v > 0.0 { Ok(v) } else { Err(format!("expected a positive number, found {v}")) }
}

pub(super) fn parse_time(text: &str) -> Result<f64, String> {
    let v = number("time", text)?;
    if v >= 0.0 { Ok(v) } else { Err(format!("expected a time >= 0 s, found {v}")) }
}

pub(super) fn parse_count(text: &str) -> Result<usize, String> {
    match text.trim().parse::<usize>() {
        Ok(n) if n > 0 => Ok(n),
        _ => Err(format!("expected a whole number >= 1, found `{}`", text.trim())),
    }
}

pub(super) fn parse_fuel(text: &str) -> Result<&'static FuelModel, String> {
    FuelModel::by_code(text).map_err(|e| e.to_string())
}

/// Splits `text` at `sep` into exactly `N` numbers.
fn numbers<const N: usize>(text: &str, sep: char, form: &str) -> Result<[f64; N], String> {
    let fields: Vec<&str> = text.split(sep).collect();
    if fields.len() != N {
        return Err(format!("expected {form}, found {} field(s)", fields.len()));
    }
    let mut out = [0.0; N];
    for (slot, field) in out.iter_mut().zip(&fields) {
        *slot = number("field", field).map_err(|e| format!("expected {form}: {e}"))?;
    }
    Ok(out)
}

pub(super) fn parse_wind(text: &str) -> Result<WindSegment, String> {
    let [start_s, speed, from_deg] = numbers::<3>(text, ':', "START:SPEED:FROM such as 0:6:110")?;
    if start_s < 0.0 {
        return Err(format!("start {start_s} s is before ignition (0 s)"));
    }
    if speed < 0.0 {
        return Err(format!("speed {speed} m/s is negative"));
    }
    Ok(WindSegment { start_s, speed_20ft_m_s: speed, from_deg })
}

pub(super) fn parse_ignition(text: &str) -> Result<Ignition, String> {
    let fields = text.split(',').count();
    let (x_m, y_m, t_s) = match fields {
        3 => {
            let [x, y, t] = numbers::<3>(text, ',', "X,Y or X,Y,T such as 3600,4500")?;
            (x, y, t)
        }
        _ => {
            let [x, y] = numbers::<2>(text, ',', "X,Y or X,Y,T such as 3600,4500")?;
            (x, y, 0.0)
        }
    };
    if t_s < 0.0 {
        return Err(format!("ignition time {t_s} s is negative"));
    }
    Ok(Ignition { x_m, y_m, t_s })
}

/// One fuel moisture class set from the command line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MoistureSetting {
    pub(super) class: MoistureClass,
    pub(super) fraction: f64,
}

/// The fuel moisture classes `--moisture` names.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum MoistureClass {
    Dead1h,
    Dead10h,
    Dead100h,
    Herb,
    Woody,
}

pub(super) fn parse_moisture(text: &str) -> Result<MoistureSetting, String> {
    let form = "CLASS=PERCENT with CLASS one of 1h, 10h, 100h, herb, woody, such as 1h=6";
    let (class, value) = text.split_once('=').ok_or_else(|| format!("expected {form}"))?;
    let class = match class.trim().to_ascii_lowercase().as_str() {
        "1h" => MoistureClass::Dead1h,
        "10h" => MoistureClass::Dead10h,
        "100h" => MoistureClass::Dead100h,
        "herb" => MoistureClass::Herb,
        "woody" => MoistureClass::Woody,
        other => return Err(format!("unknown moisture class `{other}`: expected {form}")),
    };
    let percent = number("percentage", value.trim().trim_end_matches('%'))?;
    let max = MAX_MOISTURE * 100.0;
    if !(0.0..=max).contains(&percent) {
        return Err(format!("moisture {percent} % is outside 0 to {max} % of dry mass"));
    }
    Ok(MoistureSetting { class, fraction: percent / 100.0 })
}

pub(super) fn parse_size(text: &str) -> Result<(u32, u32), String> {
    let form = "WIDTHxHEIGHT in px such as 1000x800";
    let (w, h) = text.split_once(['x', 'X', '×']).ok_or_else(|| format!("expected {form}"))?;
    let side = |s: &str| {
        s.trim()
            .parse::<u32>()
            .ok()
            .filter(|v| (plot::MIN_SIDE_PX..=plot::MAX_SIDE_PX).contains(v))
            .ok_or_else(|| {
                format!(
                    "expected {form}, each side {} to {} px; found `{}`",
                    plot::MIN_SIDE_PX,
                    plot::MAX_SIDE_PX,
                    s.trim()
                )
            })
    };
    Ok((side(w)?, side(h)?))
}

pub(super) fn parse_extent(text: &str) -> Result<Bounds, String> {
    let [x0, y0, x1, y1] = numbers::<4>(text, ',', "XMIN,YMIN,XMAX,YMAX in m")?;
    if x1 <= x0 || y1 <= y0 {
        return Err(format!(
            "XMAX must exceed XMIN and YMAX exceed YMIN, found x {x0} … {x1}, y {y0} … {y1}"
        ));
    }
    Ok(((x0, y0), (x1, y1)))
}

/// `LAT,LON` in degrees: where the local origin (0, 0) m is in WGS84.
pub(crate) fn parse_geo_origin(text: &str) -> Result<GeoOrigin, String> {
    let [lat, lon] = numbers::<2>(text, ',', "LAT,LON in degrees such as 40.0,-105.3")?;
    GeoOrigin::new(Geodetic { lat_deg: lat, lon_deg: lon, alt_m: 0.0 }, (0.0, 0.0)).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ignitions_moisture_sizes() {
        assert_eq!(parse_ignition("1,2"), Ok(Ignition { x_m: 1.0, y_m: 2.0, t_s: 0.0 }));
        assert_eq!(parse_ignition("1,2,30"), Ok(Ignition { x_m: 1.0, y_m: 2.0, t_s: 30.0 }));
        assert!(parse_ignition("1").is_err());
        assert!(parse_ignition("1,2,3,4").is_err());
        assert_eq!(
            parse_moisture("herb=45%"),
            Ok(MoistureSetting { class: MoistureClass::Herb, fraction: 0.45 })
        );
        assert!(parse_moisture("leaf=4").unwrap_err().contains("`leaf`"));
        assert!(parse_moisture("1h=600").is_err());
        assert_eq!(parse_size("640x480"), Ok((640, 480)));
        assert!(parse_size("10x480").is_err());
        assert!(parse_extent("0,0,10,-1").is_err());
    }
}
