//! Channels of multi-channel files (AFM images hold height, deflection, phase... side by side):
//! which ones a file holds and which one to read.

use super::FormatError;

/// Which channel of a file to read.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub enum ChannelChoice {
    /// The first topography channel: the first height channel named like one (Height, ZSensor,
    /// Topography, Z-Axis, HeightTrace...), else the first channel holding lengths.
    #[default]
    Default,
    /// The channel at this index of [`super::list_channels`] (from 0).
    Index(usize),
    /// The channel of this name (compared without regard to case).
    Name(String),
}

impl std::str::FromStr for ChannelChoice {
    type Err = std::convert::Infallible;
    /// A whole number is an index, anything else a name.
    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let text = text.trim();
        Ok(match text.parse::<usize>() {
            Ok(index) => ChannelChoice::Index(index),
            Err(_) => ChannelChoice::Name(text.to_string()),
        })
    }
}

impl std::fmt::Display for ChannelChoice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ChannelChoice::Default => write!(f, "default"),
            ChannelChoice::Index(index) => write!(f, "{index}"),
            ChannelChoice::Name(name) => write!(f, "'{name}'"),
        }
    }
}

/// One channel of a file.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct ChannelInfo {
    /// Position in the file's list, from 0 (what `ChannelChoice::Index` takes).
    pub index: usize,
    /// Name as the file gives it (e.g. "Height", "ZSensor", "Scan forward (Z-Axis)").
    pub name: String,
    /// Unit of the channel's values as the file gives it (e.g. "m", "nm", "V", "deg").
    pub unit: Option<String>,
    /// Whether the values are heights (a length unit, and not the name of an instrument's signal
    /// such as an AFM's amplitude or deflection): only those can be read as a height map.
    pub topography: bool,
}

/// Channel names (lower case, after removing spaces, '-' and '_') that hold topography, for the
/// default choice.
const TOPOGRAPHY_NAMES: &[&str] = &[
    "height",
    "heighttrace",
    "heightretrace",
    "zsensor",
    "zsensortrace",
    "zsensorretrace",
    "heightsensor",
    "topography",
    "topo",
    "zaxis",
    "z",
    "raw",
    "rawdata",
    "opd",
    "layer0",
];

fn squashed(name: &str) -> String {
    name.chars()
        .filter(|c| !matches!(c, ' ' | '-' | '_' | '*'))
        .flat_map(char::to_lowercase)
        .collect()
}

/// Whether a channel name says topography: a listed name, alone or in brackets after a group name
/// ("Scan forward (Z-Axis)").
pub(crate) fn is_topography_name(name: &str) -> bool {
    let inner = name
        .rsplit_once('(')
        .and_then(|(_, rest)| rest.strip_suffix(')'))
        .unwrap_or(name);
    TOPOGRAPHY_NAMES.contains(&squashed(inner).as_str())
        || TOPOGRAPHY_NAMES.contains(&squashed(name).as_str())
}

/// Whether a channel name says it is an instrument's signal rather than the surface: an AFM's
/// amplitude or deflection, or a feedback error ("Amplitude Error", "Peak Force Error"), which
/// files often store in metres too.
fn is_signal_name(name: &str) -> bool {
    let name = squashed(name);
    name.contains("amplitude") || name.contains("deflection") || name.ends_with("error")
}

/// Whether a channel the reader found in a length unit (`topography`) holds the surface's
/// heights: a topography name always does; an instrument's signal in metres does not.
pub(crate) fn holds_heights(channel: &ChannelInfo) -> bool {
    channel.topography && (is_topography_name(&channel.name) || !is_signal_name(&channel.name))
}

/// The index (into `channels`) that `choice` selects, or a typed error naming the channels there are.
pub(crate) fn select(
    format: &'static str,
    channels: &[ChannelInfo],
    choice: &ChannelChoice,
) -> Result<usize, FormatError> {
    let available = || {
        if channels.is_empty() {
            "no channel".to_string()
        } else {
            channels
                .iter()
                .map(|c| format!("{} '{}'", c.index, c.name))
                .collect::<Vec<_>>()
                .join(", ")
        }
    };
    let no_such = |asked: String| FormatError::NoSuchChannel {
        format,
        asked,
        available: available(),
    };
    let position = match choice {
        ChannelChoice::Default => channels
            .iter()
            .position(|c| c.topography && is_topography_name(&c.name))
            .or_else(|| channels.iter().position(holds_heights))
            .ok_or_else(|| {
                FormatError::not_areal(
                    format,
                    format!("no channel holds heights ({})", available()),
                )
            })?,
        ChannelChoice::Index(index) => channels
            .iter()
            .position(|c| c.index == *index)
            .ok_or_else(|| no_such(choice.to_string()))?,
        ChannelChoice::Name(name) => channels
            .iter()
            .position(|c| c.name.eq_ignore_ascii_case(name.trim()))
            .or_else(|| {
                // A name given without its group ("Z-Axis" for "Scan forward (Z-Axis)"), if only
                // one channel matches.
                let matching: Vec<usize> = channels
                    .iter()
                    .enumerate()
                    .filter(|(_, c)| {
                        c.name
                            .rsplit_once('(')
                            .and_then(|(_, rest)| rest.strip_suffix(')'))
                            .is_some_and(|inner| inner.eq_ignore_ascii_case(name.trim()))
                    })
                    .map(|(k, _)| k)
                    .collect();
                (matching.len() == 1).then(|| matching[0])
            })
            .ok_or_else(|| no_such(choice.to_string()))?,
    };
    let chosen = &channels[position];
    if !holds_heights(chosen) {
        let unit = chosen.unit.as_deref().unwrap_or("values without a unit");
        let holds = if chosen.topography {
            format!("a signal in {unit}, not the surface's heights")
        } else {
            format!("{unit}, not heights")
        };
        return Err(FormatError::not_areal(
            format,
            format!("channel {} '{}' holds {holds}", chosen.index, chosen.name),
        ));
    }
    Ok(position)
}

/// For single-channel formats: only the default, index 0 or the format's own channel name pass.
pub(crate) fn check_single(
    format: &'static str,
    choice: &ChannelChoice,
) -> Result<(), FormatError> {
    match choice {
        ChannelChoice::Default | ChannelChoice::Index(0) => Ok(()),
        ChannelChoice::Name(name)
            if is_topography_name(name) || name.eq_ignore_ascii_case("default") =>
        {
            Ok(())
        }
        other => Err(FormatError::NoSuchChannel {
            format,
            asked: other.to_string(),
            available: "one channel, 0".to_string(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn channel(index: usize, name: &str, topography: bool) -> ChannelInfo {
        ChannelInfo {
            index,
            name: name.to_string(),
            unit: Some(if topography { "m" } else { "V" }.to_string()),
            topography,
        }
    }

    #[test]
    fn default_is_the_first_topography_channel() {
        let channels = [
            channel(0, "Deflection", true),
            channel(1, "Phase", false),
            channel(2, "Scan forward (Z-Axis)", true),
        ];
        assert_eq!(select("T", &channels, &ChannelChoice::Default).unwrap(), 2);
        assert_eq!(
            select("T", &channels, &"z-axis".parse().unwrap()).unwrap(),
            2
        );
        // The deflection is in metres, but it is the cantilever's, not the surface's.
        match select("T", &channels, &"0".parse().unwrap()) {
            Err(e @ FormatError::NotAnArealMap { .. }) => assert!(
                e.to_string()
                    .contains("holds a signal in m, not the surface's heights"),
                "{e}"
            ),
            other => panic!("{other:?}"),
        }
        match select("T", &channels, &"1".parse().unwrap()) {
            Err(e @ FormatError::NotAnArealMap { .. }) => {
                assert!(e.to_string().contains("holds V, not heights"), "{e}")
            }
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            select("T", &channels, &"Friction".parse().unwrap()),
            Err(FormatError::NoSuchChannel { .. })
        ));
        assert!(check_single("T", &ChannelChoice::Index(1)).is_err());
        assert!(check_single("T", &ChannelChoice::Index(0)).is_ok());
    }

    #[test]
    fn signals_in_metres_are_not_heights() {
        for (name, heights) in [
            ("Height", true),
            ("HeightTrace", true),
            ("Z-Axis", true),
            ("Height Sensor", true),
            ("Topography", true),
            ("AmplitudeTrace", false),
            ("Amplitude Error", false),
            ("Deflection", false),
            ("DeflectionRetrace", false),
            ("Peak Force Error", false),
            ("Scan forward (Amplitude)", false),
        ] {
            assert_eq!(holds_heights(&channel(0, name, true)), heights, "{name}");
            // Without a length unit nothing is a height.
            assert!(!holds_heights(&channel(0, name, false)), "{name}");
        }
        // A file with only signals in metres has no default channel.
        let channels = [
            channel(0, "Amplitude Error", true),
            channel(1, "Phase", false),
        ];
        assert!(matches!(
            select("T", &channels, &ChannelChoice::Default),
            Err(FormatError::NotAnArealMap { .. })
        ));
    }
}
