//! Record1 (feature type, axes) and Record3 (grid size, where the points are) of `main.xml`,
//! checked before anything is allocated for the points.

use super::document::Document;
use super::FORMAT;
use crate::formats::{FormatError, Limits};

/// How an axis stores its coordinates (ISO 25178-72 `AxisType`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum AxisKind {
    /// `I`: no stored coordinate, `x = offset + increment * index`.
    Incremental,
    /// `A`: one stored value per point, `x = offset + increment * stored`.
    Absolute,
}

/// Type of the stored values of an absolute axis (ISO 25178-72 `DataType`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum DataType {
    /// `I`: 16-bit signed integer.
    Int16,
    /// `L`: 32-bit signed integer.
    Int32,
    /// `F`: IEEE 754 single precision.
    Float32,
    /// `D`: IEEE 754 double precision.
    Float64,
}

impl DataType {
    fn from_code(code: &str) -> Option<Self> {
        match code.trim().to_ascii_uppercase().as_str() {
            "I" => Some(DataType::Int16),
            "L" => Some(DataType::Int32),
            "F" => Some(DataType::Float32),
            "D" => Some(DataType::Float64),
            _ => None,
        }
    }
    /// Bytes per value in `data.bin`.
    pub fn size(self) -> usize {
        match self {
            DataType::Int16 => 2,
            DataType::Int32 | DataType::Float32 => 4,
            DataType::Float64 => 8,
        }
    }
    /// Whether NaN can mark a missing value.
    pub fn is_float(self) -> bool {
        matches!(self, DataType::Float32 | DataType::Float64)
    }
    /// The letter `main.xml` uses.
    pub fn code(self) -> char {
        match self {
            DataType::Int16 => 'I',
            DataType::Int32 => 'L',
            DataType::Float32 => 'F',
            DataType::Float64 => 'D',
        }
    }
}

/// One of CX, CY, CZ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Axis {
    /// `"CX"`, `"CY"` or `"CZ"`.
    pub name: &'static str,
    pub kind: AxisKind,
    /// Required for absolute axes, ignored for incremental ones.
    pub data_type: Option<DataType>,
    /// Metres per index step (incremental) or per stored unit (absolute); 1 when absent.
    pub increment: f64,
    /// Metres; 0 when absent or empty.
    pub offset: f64,
}

impl Axis {
    /// Type of the values `data.bin` or a `Datum` holds for this axis, `None` when it stores none.
    pub fn stored(&self) -> Option<DataType> {
        match self.kind {
            AxisKind::Absolute => self.data_type,
            AxisKind::Incremental => None,
        }
    }
    /// Metres for a stored value: `offset + increment * raw` (ISO 25178-72; sample4's raw 986
    /// with increment 0.001 and offset -0.5 is 0.486).
    pub fn metres(&self, raw: f64) -> f64 {
        self.offset + self.increment * raw
    }
}

/// Where the point data are.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Storage {
    /// `Record3/DataLink`: a binary member, little-endian, x fastest, with an optional bit mask.
    Binary {
        points: String,
        points_md5: Option<String>,
        valid: Option<String>,
        valid_md5: Option<String>,
    },
    /// `Record3/DataList`: one `Datum` per point.
    Text,
}

/// What the header says about the grid.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Header {
    pub x: Axis,
    pub y: Axis,
    pub z: Axis,
    pub nx: usize,
    pub ny: usize,
    /// Points of one layer, `nx * ny` (checked against the limits).
    pub points: usize,
    /// `SizeZ`: layers stored one after the other; only the first is read.
    pub layers: u64,
    pub storage: Storage,
    /// `Record1/Axes/Rotation` when present and not the identity.
    pub rotated: bool,
}

fn number(document: &Document, path: &str, default: f64) -> Result<f64, FormatError> {
    match document.text(path) {
        None | Some("") => Ok(default),
        Some(text) => text.parse::<f64>().map_err(|_| {
            FormatError::corrupt(FORMAT, format!("{path} is '{}', not a number", clip(text)))
        }),
    }
}

fn count(document: &Document, path: &str) -> Result<Option<u64>, FormatError> {
    match document.text(path) {
        None => Ok(None),
        Some(text) => text.parse::<u64>().map(Some).map_err(|_| {
            FormatError::corrupt(
                FORMAT,
                format!("{path} is '{}', not a point count", clip(text)),
            )
        }),
    }
}

/// At most 40 characters of untrusted text, for messages.
pub(super) fn clip(text: &str) -> String {
    let mut clipped: String = text.chars().take(40).collect();
    if clipped.len() < text.len() {
        clipped.push('…');
    }
    clipped
}

fn axis(document: &Document, name: &'static str) -> Result<Axis, FormatError> {
    let base = format!("Record1/Axes/{name}");
    if !document.has(&base) {
        return Err(FormatError::corrupt(
            FORMAT,
            format!("main.xml describes no {name} axis"),
        ));
    }
    let kind = match document
        .text(&format!("{base}/AxisType"))
        .map(|t| t.to_ascii_uppercase())
    {
        Some(t) if t == "I" => AxisKind::Incremental,
        Some(t) if t == "A" => AxisKind::Absolute,
        Some(t) => {
            return Err(FormatError::corrupt(
                FORMAT,
                format!(
                    "{name} AxisType is '{}'; it must be I (incremental) or A (absolute)",
                    clip(&t)
                ),
            ))
        }
        None => {
            return Err(FormatError::corrupt(
                FORMAT,
                format!("{name} has no AxisType"),
            ))
        }
    };
    let data_type = match document.text(&format!("{base}/DataType")) {
        None | Some("") => None,
        Some(code) => Some(DataType::from_code(code).ok_or_else(|| {
            FormatError::unsupported(
                FORMAT,
                format!(
                    "{name} DataType '{}' (known: I int16, L int32, F float32, D float64)",
                    clip(code)
                ),
            )
        })?),
    };
    if kind == AxisKind::Absolute && data_type.is_none() {
        return Err(FormatError::corrupt(
            FORMAT,
            format!("the absolute {name} axis has no DataType"),
        ));
    }
    let increment = number(document, &format!("{base}/Increment"), 1.0)?;
    let offset = number(document, &format!("{base}/Offset"), 0.0)?;
    if !increment.is_finite() || increment == 0.0 {
        return Err(FormatError::corrupt(
            FORMAT,
            format!("{name} Increment is {increment}; it must be a finite, non-zero length"),
        ));
    }
    if kind == AxisKind::Incremental && increment < 0.0 {
        return Err(FormatError::corrupt(
            FORMAT,
            format!("the incremental {name} axis has a negative Increment {increment}"),
        ));
    }
    if !offset.is_finite() {
        return Err(FormatError::corrupt(
            FORMAT,
            format!("{name} Offset is {offset}"),
        ));
    }
    Ok(Axis {
        name,
        kind,
        data_type,
        increment,
        offset,
    })
}

fn rotated(document: &Document) -> Result<bool, FormatError> {
    if !document.has("Record1/Axes/Rotation") {
        return Ok(false);
    }
    let mut rotated = false;
    for row in 1..=3 {
        for column in 1..=3 {
            let identity = if row == column { 1.0 } else { 0.0 };
            let path = format!("Record1/Axes/Rotation/r{row}{column}");
            let value = number(document, &path, identity)?;
            if (value - identity).abs() > 1e-9 {
                rotated = true;
            }
        }
    }
    Ok(rotated)
}

fn link(document: &Document, path: &str) -> Option<String> {
    document
        .text(path)
        .map(str::trim)
        .filter(|t| !t.is_empty())
        .map(str::to_string)
}

impl Header {
    /// Reads and checks the header; the grid size is checked against `limits` here, before any
    /// point is read or allocated.
    pub fn read(document: &Document, limits: &Limits) -> Result<Self, FormatError> {
        match document
            .text("Record1/FeatureType")
            .map(|t| t.to_ascii_uppercase())
        {
            Some(t) if t == "SUR" => {}
            Some(t) if t == "PRF" => {
                return Err(FormatError::not_areal(
                    FORMAT,
                    "it holds a profile (FeatureType PRF); gonio needs an areal surface (SUR)",
                ))
            }
            Some(t) if t == "PCL" => return Err(FormatError::not_areal(
                FORMAT,
                "it holds a point cloud (FeatureType PCL), points without a grid; gonio needs an \
                     areal surface (SUR)",
            )),
            Some(t) => {
                return Err(FormatError::unsupported(
                    FORMAT,
                    format!(
                        "FeatureType '{}' (known: SUR surface, PRF profile, PCL point cloud)",
                        clip(&t)
                    ),
                ))
            }
            None => {
                return Err(FormatError::corrupt(
                    FORMAT,
                    "main.xml has no Record1/FeatureType",
                ))
            }
        }
        let x = axis(document, "CX")?;
        let y = axis(document, "CY")?;
        let z = axis(document, "CZ")?;
        if z.kind != AxisKind::Absolute {
            return Err(FormatError::corrupt(
                FORMAT,
                "the CZ axis is incremental; heights must be an absolute axis",
            ));
        }
        let size_x = count(document, "Record3/MatrixDimension/SizeX")?;
        let size_y = count(document, "Record3/MatrixDimension/SizeY")?;
        let (size_x, size_y) = match (size_x, size_y) {
            (Some(sx), Some(sy)) => (sx, sy),
            _ if document.has("Record3/ListDimension") => {
                return Err(FormatError::not_areal(
                    FORMAT,
                    "its points are a list (ListDimension) without a grid",
                ))
            }
            _ => {
                return Err(FormatError::corrupt(
                    FORMAT,
                    "main.xml has no Record3/MatrixDimension SizeX and SizeY",
                ))
            }
        };
        let points = limits.check_grid(FORMAT, size_x, size_y)?;
        if size_x < 2 || size_y < 2 {
            return Err(super::single_line(size_x, size_y));
        }
        let layers = count(document, "Record3/MatrixDimension/SizeZ")?.unwrap_or(1);
        if layers == 0 {
            return Err(FormatError::corrupt(
                FORMAT,
                "SizeZ is 0: the grid has no layer",
            ));
        }
        let nx = usize::try_from(size_x)
            .map_err(|_| FormatError::corrupt(FORMAT, "SizeX exceeds the address space"))?;
        let ny = usize::try_from(size_y)
            .map_err(|_| FormatError::corrupt(FORMAT, "SizeY exceeds the address space"))?;
        let storage = match link(document, "Record3/DataLink/PointDataLink") {
            Some(points) => Storage::Binary {
                points,
                points_md5: link(document, "Record3/DataLink/MD5ChecksumPointData"),
                valid: link(document, "Record3/DataLink/ValidPointsLink"),
                valid_md5: link(document, "Record3/DataLink/MD5ChecksumValidPoints"),
            },
            None if document.has_data_list() => Storage::Text,
            None => {
                return Err(FormatError::corrupt(
                    FORMAT,
                    "Record3 has neither a DataLink to binary data nor a DataList of points",
                ))
            }
        };
        Ok(Header {
            x,
            y,
            z,
            nx,
            ny,
            points,
            layers,
            storage,
            rotated: rotated(document)?,
        })
    }

    /// The axes with stored values, in the order a point stores them (x, y, z).
    pub fn stored_axes(&self) -> Vec<Axis> {
        [self.x, self.y, self.z]
            .into_iter()
            .filter(|a| a.stored().is_some())
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header(xml: &str) -> Result<Header, FormatError> {
        let document = Document::parse(xml).unwrap();
        Header::read(&document, &Limits::default())
    }

    fn surface(axes: &str, record3: &str) -> String {
        format!(
            "<ISO5436_2><Record1><FeatureType>SUR</FeatureType><Axes>{axes}</Axes></Record1>\
             <Record3>{record3}</Record3></ISO5436_2>"
        )
    }

    const AXES: &str = "<CX><AxisType>I</AxisType><DataType>D</DataType><Increment>2e-6</Increment>\
        <Offset>0</Offset></CX><CY><AxisType>I</AxisType><Increment>3e-6</Increment></CY>\
        <CZ><AxisType>A</AxisType><DataType>I</DataType><Increment>0.001</Increment><Offset>-0.5</Offset></CZ>";

    #[test]
    fn reads_axes_grid_and_link() {
        let h = header(&surface(
            AXES,
            "<MatrixDimension><SizeX>4</SizeX><SizeY>3</SizeY><SizeZ>2</SizeZ></MatrixDimension>\
             <DataLink><PointDataLink>bindata/data.bin</PointDataLink></DataLink>",
        ))
        .unwrap();
        assert_eq!((h.nx, h.ny, h.points, h.layers), (4, 3, 12, 2));
        assert_eq!(h.x.increment, 2e-6);
        assert_eq!(h.y.kind, AxisKind::Incremental);
        assert_eq!(h.z.data_type, Some(DataType::Int16));
        // The sample4 decoding: 986 -> 0.486.
        assert!((h.z.metres(986.0) - 0.486).abs() < 1e-12);
        assert_eq!(h.stored_axes().len(), 1);
        assert!(!h.rotated);
        assert!(
            matches!(h.storage, Storage::Binary { ref points, .. } if points == "bindata/data.bin")
        );
    }

    #[test]
    fn refuses_profiles_point_clouds_and_huge_grids() {
        let profile = surface(AXES, "").replace("SUR", "PRF");
        assert!(matches!(
            header(&profile),
            Err(FormatError::NotAnArealMap { .. })
        ));
        let cloud = surface(AXES, "<ListDimension>5</ListDimension>").replace("SUR", "PCL");
        assert!(matches!(
            header(&cloud),
            Err(FormatError::NotAnArealMap { .. })
        ));
        let huge = surface(
            AXES,
            "<MatrixDimension><SizeX>1000000000</SizeX><SizeY>1000000000</SizeY></MatrixDimension><DataList/>",
        );
        assert!(matches!(header(&huge), Err(FormatError::TooLarge { .. })));
        let line = surface(
            AXES,
            "<MatrixDimension><SizeX>10</SizeX><SizeY>1</SizeY></MatrixDimension><DataList/>",
        );
        assert!(matches!(
            header(&line),
            Err(FormatError::NotAnArealMap { .. })
        ));
    }

    #[test]
    fn refuses_inconsistent_axes() {
        let no_type = AXES.replace("<DataType>I</DataType>", "");
        let xml = surface(
            &no_type,
            "<MatrixDimension><SizeX>2</SizeX><SizeY>2</SizeY></MatrixDimension><DataList/>",
        );
        assert!(matches!(header(&xml), Err(FormatError::Corrupt { .. })));
        let zero = AXES.replace("2e-6", "0");
        let xml = surface(
            &zero,
            "<MatrixDimension><SizeX>2</SizeX><SizeY>2</SizeY></MatrixDimension><DataList/>",
        );
        assert!(matches!(header(&xml), Err(FormatError::Corrupt { .. })));
        let odd = AXES.replace("<DataType>I</DataType>", "<DataType>Q</DataType>");
        let xml = surface(
            &odd,
            "<MatrixDimension><SizeX>2</SizeX><SizeY>2</SizeY></MatrixDimension><DataList/>",
        );
        assert!(matches!(header(&xml), Err(FormatError::Unsupported { .. })));
    }

    #[test]
    fn rotation_other_than_identity_is_noticed() {
        let rotated = format!(
            "{AXES}<Rotation><r11>1</r11><r12>0</r12><r13>0</r13><r21>0</r21><r22>0.98</r22>\
             <r23>-0.17</r23><r31>0</r31><r32>0.17</r32><r33>0.98</r33></Rotation>"
        );
        let xml = surface(
            &rotated,
            "<MatrixDimension><SizeX>2</SizeX><SizeY>2</SizeY></MatrixDimension><DataList/>",
        );
        assert!(header(&xml).unwrap().rotated);
    }
}
