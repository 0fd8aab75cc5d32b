//! ISO 25178-72 X3P reader.
//!
//! An X3P file is a zip archive holding `main.xml` (possibly inside a sub-folder, possibly with a
//! UTF-8 byte-order mark), the point data (`bindata/data.bin`, or a `DataList` inside `main.xml`),
//! optionally `bindata/valid.bin` and `md5checksum.hex`. Only areal surfaces (`FeatureType SUR`)
//! are height maps; profiles and point clouds are refused with [`FormatError::NotAnArealMap`].
//!
//! Heights are `z = Offset + Increment * stored` for every data type (ISO 25178-72 and the openGPS
//! sample4: stored 986 with Increment 0.001 and Offset -0.5 is 0.486 m). Lengths are metres. Of
//! several layers (`SizeZ > 1`) the first is read. Missing points are NaN in float data, an empty
//! `Datum`, or a 0 bit in `valid.bin` (for any data type). Checksum mismatches become warnings in
//! [`crate::surface::Metadata::warnings`], never errors. The grid size is checked against
//! [`crate::formats::Limits`] before anything is allocated for the points, and every archive member
//! against the decompression limit.

mod archive;
pub(super) mod checksum;
mod document;
mod grid;
mod header;
mod md5;
pub(super) mod metadata;
mod points;

use super::{FormatError, ReadOptions};
use crate::surface::HeightMap;
use archive::Archive;
use document::Document;
use grid::Along;
use header::{Header, Storage};

/// Name used in errors.
const FORMAT: &str = "X3P";

/// The error for a grid of a single row or column, which X3P readers take for a profile: the
/// reader refuses to read one and the writer to write one.
pub(super) fn single_line(
    size_x: impl std::fmt::Display,
    size_y: impl std::fmt::Display,
) -> FormatError {
    FormatError::not_areal(
        FORMAT,
        format!("its {size_x} x {size_y} grid is a single line of points, a profile"),
    )
}

/// Whether the bytes look like an X3P archive: a zip (local header magic `PK\x03\x04`) that names a
/// `main.xml` member (a zip without one is not X3P).
pub(crate) fn detect(bytes: &[u8]) -> bool {
    const NAME: &[u8] = b"main.xml";
    bytes.starts_with(b"PK\x03\x04") && bytes.windows(NAME.len()).any(|window| window == NAME)
}

/// Reads the first layer of an X3P surface as a height map in metres.
pub(crate) fn read(bytes: &[u8], options: &ReadOptions) -> Result<HeightMap, FormatError> {
    let mut maps = read_together(&[bytes], options);
    maps.pop().expect("one file, one result")
}

/// Reads several X3P files, one result per file: what [`read`] gives for each, faster. Their point
/// data are inflated in turn, a piece of each file at a time, so that the pieces' MD5 digests are
/// computed together ([`md5::Md5::update_together`]): hashing is as costly as inflating and one
/// stream at a time leaves most of the CPU idle.
pub(crate) fn read_together(
    files: &[&[u8]],
    options: &ReadOptions,
) -> Vec<Result<HeightMap, FormatError>> {
    let mut opened: Vec<Result<Opened, FormatError>> = files
        .iter()
        .map(|bytes| Opened::open(bytes, options))
        .collect();
    let failures = stream_together(&mut opened);
    opened
        .into_iter()
        .zip(failures)
        .map(|(opened, failure)| match failure {
            Some(error) => Err(error),
            None => opened.and_then(Opened::finish),
        })
        .collect()
}

/// An X3P file read up to its point data: [`Opened::open`] reads the document, its header and the
/// checksum of `main.xml`, and decodes point data that are not heights only; heights-only data are
/// then streamed ([`stream_together`]); [`Opened::finish`] applies the mask and builds the map.
struct Opened<'a> {
    archive: Archive<'a>,
    folder: String,
    header: Header,
    metadata: crate::surface::Metadata,
    warnings: Vec<String>,
    points: Points,
}

/// The point data of an opened file.
enum Points {
    /// Already decoded: a text list, or records that are not heights only.
    Decoded(points::Columns),
    /// Heights only, still to be inflated from member `index` (named `name`, with the declared
    /// MD5 digest `md5`) by `heights`.
    Streamed {
        index: usize,
        name: String,
        md5: Option<String>,
        heights: points::HeightsStream,
    },
}

impl<'a> Opened<'a> {
    fn open(bytes: &'a [u8], options: &ReadOptions) -> Result<Self, FormatError> {
        let mut archive = Archive::open(bytes, &options.limits)?;
        let main = archive.main_xml()?;
        let main_bytes = archive.read(main.index)?;
        let document = Document::parse(document::xml_text(&main_bytes)?)?;
        let header = Header::read(&document, &options.limits)?;
        let mut warnings = Vec::new();

        let checksum_link = document
            .text("Record4/ChecksumFile")
            .filter(|t| !t.is_empty())
            .unwrap_or("md5checksum.hex");
        match archive.find(&main.folder, checksum_link) {
            Some(index) => {
                let content = archive.read(index)?;
                match checksum::digest_in_checksum_file(&content) {
                    Some(digest) => {
                        checksum::verify("main.xml", Some(&digest), &main_bytes, &mut warnings)
                    }
                    None => warnings.push(format!(
                        "the X3P checksum file {} holds no MD5 digest; main.xml was not checked",
                        archive.name(index)
                    )),
                }
            }
            None => warnings.push(format!(
                "the X3P archive has no checksum file {checksum_link}; main.xml was not checked"
            )),
        }

        let points = match &header.storage {
            Storage::Binary {
                points, points_md5, ..
            } => {
                let index = archive.find(&main.folder, points).ok_or_else(|| {
                    FormatError::corrupt(
                        FORMAT,
                        format!(
                            "main.xml links the point data {}, which the archive does not hold",
                            header::clip(points)
                        ),
                    )
                })?;
                let size_hint = archive.declared_size(index);
                match points::HeightsStream::new(&header, size_hint) {
                    // Heights only (the usual layout): inflated, checked and decoded piece by
                    // piece, later.
                    Some(heights) => Points::Streamed {
                        index,
                        name: points.clone(),
                        md5: points_md5.clone(),
                        heights,
                    },
                    None => {
                        let data = archive.read(index)?;
                        checksum::verify(points, points_md5.as_deref(), &data, &mut warnings);
                        Points::Decoded(points::decode_binary(&header, &data, &mut warnings)?)
                    }
                }
            }
            Storage::Text => {
                Points::Decoded(points::decode_text(&header, &document, &mut warnings)?)
            }
        };
        let metadata = metadata::metadata(&document);
        Ok(Self {
            archive,
            folder: main.folder,
            header,
            metadata,
            warnings,
            points,
        })
    }

    /// The map, once the point data are decoded: the valid-point mask applied, the grid's
    /// spacings read, the warnings of the whole read in its metadata.
    fn finish(self) -> Result<HeightMap, FormatError> {
        let Self {
            mut archive,
            folder,
            header,
            mut metadata,
            mut warnings,
            points,
        } = self;
        let mut columns = match points {
            Points::Decoded(columns) => columns,
            Points::Streamed { heights, .. } => heights.finish(&header, &mut warnings)?,
        };
        if let Storage::Binary {
            valid: Some(valid),
            valid_md5,
            ..
        } = &header.storage
        {
            match archive.find(&folder, valid) {
                Some(index) => {
                    let bits = archive.read(index)?;
                    checksum::verify(valid, valid_md5.as_deref(), &bits, &mut warnings);
                    points::apply_valid_bits(&mut columns.z, &bits)?;
                }
                None => warnings.push(format!(
                    "main.xml links the valid-point mask {}, which the archive does not hold; \
                     every non-NaN point was taken as valid",
                    header::clip(valid)
                )),
            }
        }

        if header.layers > 1 {
            warnings.push(format!(
                "the X3P file holds {} layers; only the first was read",
                header.layers
            ));
        }
        if header.rotated {
            warnings.push(
                "the X3P file places its data with a rotation (Record1/Axes/Rotation); heights are \
                 read in the instrument's own axes and the rotation is ignored"
                    .to_string(),
            );
        }
        if let Some(data_type) = header.z.stored().filter(|t| t.is_float()) {
            if header.z.increment != 1.0 {
                warnings.push(format!(
                    "CZ Increment {:e} was applied to the {} heights as ISO 25178-72 says; some \
                     writers (x3ptools) store metres and leave another Increment, so check the \
                     height scale",
                    header.z.increment,
                    if data_type.code() == 'F' {
                        "float32"
                    } else {
                        "float64"
                    }
                ));
            }
        }

        let dx = grid::spacing(&header.x, columns.x.as_deref(), header.nx, Along::Columns)?;
        let dy = grid::spacing(&header.y, columns.y.as_deref(), header.nx, Along::Rows)?;
        let heights = std::mem::take(&mut columns.z);
        drop(columns);
        let mut map = super::build_map(FORMAT, header.nx, header.ny, dx, dy, heights)?;
        metadata.warnings = warnings;
        map.metadata = metadata;
        Ok(map)
    }
}

/// One file's heights-only point data being streamed by [`stream_together`].
struct Stream<'o, 'a> {
    /// The file's position among those read together.
    file: usize,
    member: archive::Member<'o, 'a>,
    digest: checksum::StreamedDigest<'o>,
    heights: &'o mut points::HeightsStream,
    warnings: &'o mut Vec<String>,
    /// The last piece inflated: `piece[..length]`.
    piece: Vec<u8>,
    length: usize,
}

/// Streams the heights-only point data of every opened file, a piece of each in turn: each piece
/// is decoded, and the pieces' digests are computed together, while the pieces are in the cache.
/// Returns, per file, the error that ended its stream.
fn stream_together(opened: &mut [Result<Opened<'_>, FormatError>]) -> Vec<Option<FormatError>> {
    let mut failures: Vec<Option<FormatError>> = opened.iter().map(|_| None).collect();
    let mut streams: Vec<Stream> = Vec::new();
    for (file, opened) in opened.iter_mut().enumerate() {
        let Ok(Opened {
            archive,
            points:
                Points::Streamed {
                    index,
                    name,
                    md5,
                    heights,
                },
            warnings,
            ..
        }) = opened
        else {
            continue;
        };
        match archive.member(*index) {
            Ok(member) => {
                let digest = checksum::StreamedDigest::new(name, md5.as_deref(), warnings);
                streams.push(Stream {
                    file,
                    member,
                    digest,
                    heights,
                    warnings,
                    piece: vec![0u8; archive::PIECE_BYTES],
                    length: 0,
                });
            }
            Err(error) => failures[file] = Some(error),
        }
    }
    while !streams.is_empty() {
        // Inflate and decode the next piece of every stream.
        let mut k = 0;
        while k < streams.len() {
            let stream = &mut streams[k];
            match stream.member.fill(&mut stream.piece) {
                Ok(length) => {
                    stream.heights.push(&stream.piece[..length]);
                    stream.length = length;
                    k += 1;
                }
                Err(error) => failures[streams.swap_remove(k).file] = Some(error),
            }
        }
        // Hash the pieces together.
        let (mut hashes, mut hashed): (Vec<&mut md5::Md5>, Vec<&[u8]>) = (Vec::new(), Vec::new());
        for stream in &mut streams {
            if let Some(hash) = stream.digest.hash() {
                hashes.push(hash);
                hashed.push(&stream.piece[..stream.length]);
            }
        }
        md5::Md5::update_together(&mut hashes, &hashed);
        // A piece shorter than the buffer was its member's last.
        let mut k = 0;
        while k < streams.len() {
            if streams[k].length < streams[k].piece.len() {
                let stream = streams.swap_remove(k);
                stream.digest.finish(stream.warnings);
            } else {
                k += 1;
            }
        }
    }
    failures
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;
    use zip::write::SimpleFileOptions;

    fn zip(members: &[(&str, &[u8])]) -> Vec<u8> {
        let mut writer = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
        for (name, content) in members {
            writer
                .start_file(*name, SimpleFileOptions::default())
                .unwrap();
            writer.write_all(content).unwrap();
        }
        writer.finish().unwrap().into_inner()
    }

    fn main_xml(record3: &str, z_type: &str) -> String {
        format!(
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<p:ISO5436_2 xmlns:p=\"http://www.opengps.eu/2008/ISO5436_2\">\
             <Record1><Revision>ISO5436 - 2000</Revision><FeatureType>SUR</FeatureType><Axes>\
             <CX><AxisType>I</AxisType><DataType>D</DataType><Increment>2e-6</Increment><Offset>0</Offset></CX>\
             <CY><AxisType>I</AxisType><DataType>D</DataType><Increment>3e-6</Increment><Offset>0</Offset></CY>\
             <CZ><AxisType>A</AxisType><DataType>{z_type}</DataType></CZ></Axes></Record1>\
             <Record2><Instrument><Manufacturer>Acme</Manufacturer><Model>Probe 1</Model></Instrument>\
             <ProbingSystem><Identification>x50</Identification></ProbingSystem></Record2>\
             <Record3>{record3}</Record3><Record4><ChecksumFile>md5checksum.hex</ChecksumFile></Record4>\
             </p:ISO5436_2>"
        )
    }

    fn checksum_file(xml: &[u8]) -> Vec<u8> {
        format!("{} *main.xml\n", checksum::md5_hex(xml)).into_bytes()
    }

    const GRID: &str =
        "<MatrixDimension><SizeX>3</SizeX><SizeY>2</SizeY><SizeZ>1</SizeZ></MatrixDimension>";

    #[test]
    fn detect_needs_zip_magic_and_main_xml() {
        let xml = main_xml(GRID, "D");
        assert!(detect(&zip(&[("main.xml", xml.as_bytes())])));
        assert!(!detect(&zip(&[("other.xml", xml.as_bytes())])));
        assert!(!detect(xml.as_bytes()));
    }

    #[test]
    fn binary_float32_with_mask_and_checksums() {
        let values: [f32; 6] = [1.0, 2.0, f32::NAN, 4.0, 5.0, 6.0];
        let data: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        let valid = [0b0010_1111u8]; // point 4 invalid, point 2 NaN
        let record3 = format!(
            "{GRID}<DataLink><PointDataLink>bindata/data.bin</PointDataLink>\
             <MD5ChecksumPointData>{}</MD5ChecksumPointData><ValidPointsLink>bindata/valid.bin</ValidPointsLink>\
             <MD5ChecksumValidPoints>{}</MD5ChecksumValidPoints></DataLink>",
            checksum::md5_hex(&data).to_uppercase(),
            checksum::md5_hex(&valid)
        );
        let xml = main_xml(&record3, "F");
        let bytes = zip(&[
            ("main.xml", xml.as_bytes()),
            ("md5checksum.hex", &checksum_file(xml.as_bytes())),
            ("bindata/data.bin", &data),
            ("bindata/valid.bin", &valid),
        ]);
        let map = read(&bytes, &ReadOptions::default()).unwrap();
        assert_eq!((map.nx(), map.ny(), map.dx(), map.dy()), (3, 2, 2e-6, 3e-6));
        assert_eq!(map.get(0, 0), 1.0);
        assert_eq!(map.get(0, 1), 4.0);
        assert!(!map.is_valid(2, 0) && !map.is_valid(1, 1));
        assert_eq!(map.valid_count(), 4);
        assert!(
            map.metadata.warnings.is_empty(),
            "{:?}",
            map.metadata.warnings
        );
        assert_eq!(map.metadata.instrument.as_deref(), Some("Acme Probe 1"));
        assert_eq!(map.metadata.magnification, Some(50.0));
    }

    #[test]
    fn folder_bom_and_checksum_mismatch() {
        let record3 = format!(
            "{GRID}<DataList>{}</DataList>",
            "<Datum>1e-6</Datum>".repeat(6)
        );
        let mut xml = b"\xEF\xBB\xBF".to_vec();
        xml.extend_from_slice(main_xml(&record3, "D").as_bytes());
        let bytes = zip(&[
            ("scan/main.xml", &xml),
            (
                "scan/md5checksum.hex",
                b"00000000000000000000000000000000 *main.xml",
            ),
        ]);
        let map = read(&bytes, &ReadOptions::default()).unwrap();
        assert_eq!(map.valid_count(), 6);
        assert_eq!(map.metadata.warnings.len(), 1);
        assert!(map.metadata.warnings[0].contains("main.xml"));
    }

    #[test]
    fn hostile_inputs_are_typed_errors() {
        let huge = "<MatrixDimension><SizeX>1000000000</SizeX><SizeY>1000000000</SizeY><SizeZ>1</SizeZ>\
             </MatrixDimension><DataLink><PointDataLink>bindata/data.bin</PointDataLink></DataLink>";
        let xml = main_xml(huge, "D");
        let bytes = zip(&[
            ("main.xml", xml.as_bytes()),
            ("bindata/data.bin", &[0u8; 16]),
        ]);
        assert!(matches!(
            read(&bytes, &ReadOptions::default()),
            Err(FormatError::TooLarge { .. })
        ));
        // Missing data member, short data, truncated archive.
        let linked =
            format!("{GRID}<DataLink><PointDataLink>bindata/data.bin</PointDataLink></DataLink>");
        let xml = main_xml(&linked, "D");
        let missing = zip(&[("main.xml", xml.as_bytes())]);
        assert!(matches!(
            read(&missing, &ReadOptions::default()),
            Err(FormatError::Corrupt { .. })
        ));
        let short = zip(&[
            ("main.xml", xml.as_bytes()),
            ("bindata/data.bin", &[0u8; 40]),
        ]);
        assert!(matches!(
            read(&short, &ReadOptions::default()),
            Err(FormatError::Truncated { .. })
        ));
        let whole = zip(&[
            ("main.xml", xml.as_bytes()),
            ("bindata/data.bin", &[0u8; 48]),
        ]);
        assert!(read(&whole, &ReadOptions::default()).is_ok());
        for cut in (0..whole.len()).step_by(7) {
            assert!(read(&whole[..cut], &ReadOptions::default()).is_err());
        }
        // Decompression limit.
        let mut options = ReadOptions::default();
        options.limits.max_decompressed_bytes = 40;
        assert!(matches!(
            read(&whole, &options),
            Err(FormatError::DecompressionLimit { limit: 40, .. })
        ));
    }
}
