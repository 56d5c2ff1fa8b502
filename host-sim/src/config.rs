//! The flight-computer configuration as TOML: missing fields take the dissertation's defaults,
//! unknown fields are errors, and every error names the file and the field.

use std::fmt;
use std::path::{Path, PathBuf};

use crate::input;
use firetrack_core::config::Config;

/// Why a configuration file could not be used.
#[derive(Debug)]
pub enum LoadError {
    /// The file could not be read, is larger than [`input::MAX_TOML_BYTES`] or is not UTF-8
    /// (the message names the file).
    Read(String),
    /// The file is not valid TOML for a [`Config`] (the message names the file, line and column).
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        message: String,
    },
    /// A value is impossible.
    Invalid {
        /// The file.
        path: PathBuf,
        /// Which field, and why.
        source: firetrack_core::config::Error,
    },
}

impl fmt::Display for LoadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Read(message) => write!(f, "{message}"),
            Self::Parse { message, .. } => write!(f, "{message}"),
            Self::Invalid { path, source } => write!(f, "{}: {source}", path.display()),
        }
    }
}

impl std::error::Error for LoadError {}

/// Parses and validates a configuration from TOML text; `path` is used in messages only.
///
/// # Errors
/// [`LoadError::Parse`] or [`LoadError::Invalid`].
pub fn parse(text: &str, path: &Path) -> Result<Config, LoadError> {
    let config: Config = toml::from_str(text).map_err(|e| {
        let mut message = toml_error(path, text, &e);
        if crate::scenario::parse(text, path).is_ok() {
            message.push_str(
                "; that is a scenario file, and this command takes a flight configuration \
                 (`firetrack config defaults` prints one): give its [flight] sections without `flight.`",
            );
        }
        LoadError::Parse { path: path.to_owned(), message }
    })?;
    config.validate().map_err(|source| LoadError::Invalid { path: path.to_owned(), source })?;
    Ok(config)
}

/// Reads, parses and validates a configuration file.
///
/// # Errors
/// [`LoadError`] naming the file and what is wrong.
pub fn load(path: &Path) -> Result<Config, LoadError> {
    let text = input::read_text(path, input::MAX_TOML_BYTES).map_err(LoadError::Read)?;
    parse(&text, path)
}

/// Whether `name` is a section of the flight configuration (a field of [`Config`]; under
/// `[flight]` in a scenario file).
pub fn is_flight_section(name: &str) -> bool {
    toml::Value::try_from(Config::default()).is_ok_and(|v| v.as_table().is_some_and(|t| t.contains_key(name)))
}

/// The field an "unknown field" error names, if that is the error.
pub fn unknown_field(e: &toml::de::Error) -> Option<&str> {
    e.message().strip_prefix("unknown field `")?.split('`').next()
}

/// A TOML error as one line naming the file: `FILE:LINE:COLUMN: message (in `the line`)`,
/// the message cut short and the line quoted as an [`input::excerpt`] (TOML's own form spans
/// several lines and quotes the file in full).
pub fn toml_error(path: &Path, text: &str, e: &toml::de::Error) -> String {
    let message = input::message(&e.message().trim().replace('\n', "; "));
    let Some(span) = e.span() else { return format!("{}: {message}", path.display()) };
    let before = text.get(..span.start).unwrap_or("");
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    let source = input::excerpt(text.lines().nth(line - 1).unwrap_or("").trim().as_bytes());
    format!("{}:{line}:{col}: {message} (in `{source}`)", path.display())
}

/// The configuration as TOML.
///
/// # Errors
/// The serialiser's error (not expected for a [`Config`]).
pub fn to_toml(config: &Config) -> Result<String, toml::ser::Error> {
    toml::to_string(config)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_round_trip_through_toml() {
        let text = to_toml(&Config::default()).unwrap();
        let back = parse(&text, Path::new("defaults.toml")).unwrap();
        assert_eq!(back, Config::default());
        assert!(text.contains("zone_weight_max"), "{text}");
    }

    #[test]
    fn missing_fields_take_defaults() {
        let c = parse("[cost]\nalpha = 0.5\n", Path::new("a.toml")).unwrap();
        assert_eq!(c.cost.alpha, 0.5);
        assert_eq!(c.cost.safe_distance_m, 200.0);
    }

    #[test]
    fn errors_name_file_and_field() {
        let e = parse("[cost]\nzone_weight_min = 2.0\n", Path::new("bad.toml")).unwrap_err();
        let msg = e.to_string();
        assert!(msg.starts_with("bad.toml: config field `cost.zone_weight_mid`"), "{msg}");
        let e = parse("[cost]\nalpah = 0.5\n", Path::new("typo.toml")).unwrap_err();
        let msg = e.to_string();
        assert!(msg.starts_with("typo.toml:2:1: unknown field `alpah`, expected one of `alpha`"), "{msg}");
        assert!(msg.ends_with("`obstacle` (in `alpah = 0.5`)") && !msg.contains('\n'), "{msg}");
        let e = load(Path::new("/nonexistent/firetrack.toml")).unwrap_err();
        assert!(e.to_string().starts_with("/nonexistent/firetrack.toml: cannot read"), "{e}");
    }

    #[test]
    fn a_scenario_file_given_as_a_flight_configuration_says_so() {
        let msg = parse("[flight.predictor]\nkind = \"extrapolation\"\n", Path::new("s.toml"))
            .unwrap_err()
            .to_string();
        assert!(msg.starts_with("s.toml:1:2: unknown field `flight`"), "{msg}");
        assert!(
            msg.ends_with("give its [flight] sections without `flight.`") && !msg.contains('\n'),
            "{msg}"
        );
        // Another unknown field gets no such hint.
        let msg = parse("[predictr]\n", Path::new("t.toml")).unwrap_err().to_string();
        assert!(!msg.contains("scenario"), "{msg}");
    }
}
