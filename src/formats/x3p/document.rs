//! `main.xml` read with quick-xml 0.37 in two streaming passes: the first keeps the text of every
//! leaf element by its path (`Record1/Axes/CX/Increment`), skipping the point list; the second walks
//! the document again and visits the `Record3/DataList` points only once the header has been checked
//! against the limits, so a huge list never costs memory before its grid size is known.

use super::FORMAT;
use crate::formats::FormatError;
use quick_xml::events::Event;
use quick_xml::Reader;
use std::collections::HashMap;

/// Deeper nesting than this is not X3P (its schema is five levels deep).
const MAX_DEPTH: usize = 64;

/// Path of the point list below the root element.
const DATA_LIST: &str = "Record3/DataList";

/// The parsed document: leaf texts by path, and where its point list starts.
pub(super) struct Document<'a> {
    xml: &'a str,
    leaves: HashMap<String, String>,
    /// Whether there is a point list; `None` without one.
    data_list: Option<DataListStart>,
}

#[derive(Clone, Copy)]
enum DataListStart {
    /// `<DataList/>`: a list without points.
    Empty,
    /// `<DataList>...</DataList>`.
    WithContent,
}

/// The text of `main.xml`: UTF-8, without a byte-order mark.
pub(super) fn xml_text(bytes: &[u8]) -> Result<&str, FormatError> {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    if bytes.starts_with(b"\xFF\xFE") || bytes.starts_with(b"\xFE\xFF") {
        return Err(FormatError::unsupported(
            FORMAT,
            "main.xml is encoded in UTF-16; only UTF-8 is read",
        ));
    }
    std::str::from_utf8(bytes).map_err(|error| {
        FormatError::corrupt(FORMAT, format!("main.xml is not valid UTF-8 ({error})"))
    })
}

fn xml_error(error: impl std::fmt::Display, position: u64) -> FormatError {
    FormatError::corrupt(
        FORMAT,
        format!("main.xml is not well-formed XML near byte {position}: {error}"),
    )
}

fn local_name(name: &[u8]) -> String {
    String::from_utf8_lossy(name).into_owned()
}

impl<'a> Document<'a> {
    /// First pass: leaf texts and the position of the point list.
    pub fn parse(xml: &'a str) -> Result<Self, FormatError> {
        let mut reader = Reader::from_str(xml);
        let mut stack: Vec<String> = Vec::new();
        let mut text = String::new();
        let mut leaves = HashMap::new();
        let mut data_list = None;
        // Depth of the DataList element while inside it: its content is not collected here.
        let mut skipping: Option<usize> = None;
        let mut saw_root = false;
        loop {
            let event = reader
                .read_event()
                .map_err(|error| xml_error(error, reader.error_position()))?;
            match event {
                Event::Start(start) => {
                    if stack.len() >= MAX_DEPTH {
                        return Err(FormatError::corrupt(
                            FORMAT,
                            format!("main.xml nests elements deeper than {MAX_DEPTH} levels"),
                        ));
                    }
                    saw_root = true;
                    stack.push(local_name(start.local_name().as_ref()));
                    text.clear();
                    if skipping.is_none() && path_of(&stack) == DATA_LIST {
                        skipping = Some(stack.len());
                        if data_list.is_none() {
                            data_list = Some(DataListStart::WithContent);
                        }
                    }
                }
                Event::Empty(empty) => {
                    saw_root = true;
                    if skipping.is_none() {
                        stack.push(local_name(empty.local_name().as_ref()));
                        let path = path_of(&stack);
                        if path == DATA_LIST && data_list.is_none() {
                            data_list = Some(DataListStart::Empty);
                        }
                        // An empty element is present with an empty text (`<Offset/>`).
                        leaves.entry(path).or_insert_with(String::new);
                        stack.pop();
                    }
                    text.clear();
                }
                Event::Text(content) if skipping.is_none() => {
                    let unescaped = content
                        .unescape()
                        .map_err(|error| xml_error(error, reader.buffer_position()))?;
                    text.push_str(&unescaped);
                }
                Event::CData(content) if skipping.is_none() => {
                    text.push_str(&String::from_utf8_lossy(&content.into_inner()));
                }
                Event::End(_) => {
                    if skipping.is_none() {
                        let trimmed = text.trim();
                        if !trimmed.is_empty() && stack.len() > 1 {
                            leaves
                                .entry(path_of(&stack))
                                .or_insert_with(|| trimmed.to_string());
                        } else if stack.len() > 1 {
                            leaves.entry(path_of(&stack)).or_insert_with(String::new);
                        }
                    }
                    if skipping == Some(stack.len()) {
                        skipping = None;
                    }
                    stack.pop();
                    text.clear();
                }
                Event::Eof => break,
                _ => {}
            }
        }
        if !saw_root {
            return Err(FormatError::corrupt(FORMAT, "main.xml holds no element"));
        }
        Ok(Self {
            xml,
            leaves,
            data_list,
        })
    }

    /// Text of the leaf at `path` below the root (`Record1/FeatureType`), trimmed; `Some("")` for
    /// an element that is present but empty.
    pub fn text(&self, path: &str) -> Option<&str> {
        self.leaves.get(path).map(String::as_str)
    }

    /// Whether any element at `path` or below it exists.
    pub fn has(&self, path: &str) -> bool {
        self.leaves.contains_key(path) || {
            let prefix = format!("{path}/");
            self.leaves.keys().any(|key| key.starts_with(&prefix))
        }
    }

    /// All leaves, for searches by name (magnification).
    pub fn leaves(&self) -> impl Iterator<Item = (&str, &str)> {
        self.leaves.iter().map(|(k, v)| (k.as_str(), v.as_str()))
    }

    /// Whether the document has a `Record3/DataList`.
    pub fn has_data_list(&self) -> bool {
        self.data_list.is_some()
    }

    /// Second pass over the point list: calls `visit(index, text)` for the first `wanted` `Datum`
    /// elements (text trimmed, `""` for `<Datum/>`), counts the rest, and returns the count.
    pub fn for_each_datum(
        &self,
        wanted: usize,
        mut visit: impl FnMut(usize, &str) -> Result<(), FormatError>,
    ) -> Result<u64, FormatError> {
        if !matches!(self.data_list, Some(DataListStart::WithContent)) {
            return Ok(0);
        }
        let mut reader = Reader::from_str(self.xml);
        // Element names while outside the list; placeholders for depth inside it.
        let mut names: Vec<String> = Vec::new();
        let mut list_depth: Option<usize> = None;
        let mut in_datum = false;
        let mut text = String::new();
        let mut count: u64 = 0;
        let mut emit = |text: &str, count: &mut u64| -> Result<(), FormatError> {
            if let Ok(index) = usize::try_from(*count) {
                if index < wanted {
                    visit(index, text.trim())?;
                }
            }
            *count += 1;
            Ok(())
        };
        loop {
            let event = reader
                .read_event()
                .map_err(|error| xml_error(error, reader.error_position()))?;
            match (list_depth, event) {
                (None, Event::Start(element)) => {
                    names.push(local_name(element.local_name().as_ref()));
                    if path_of(&names) == DATA_LIST {
                        list_depth = Some(names.len());
                    }
                }
                (None, Event::End(_)) => {
                    names.pop();
                }
                (Some(list), Event::Start(element)) => {
                    if names.len() == list && element.local_name().as_ref() == b"Datum" {
                        in_datum = true;
                        text.clear();
                    }
                    names.push(String::new());
                }
                (Some(list), Event::Empty(element))
                    if names.len() == list && element.local_name().as_ref() == b"Datum" =>
                {
                    emit("", &mut count)?;
                }
                (Some(_), Event::Text(content)) if in_datum && count < wanted as u64 => {
                    let unescaped = content
                        .unescape()
                        .map_err(|error| xml_error(error, reader.buffer_position()))?;
                    text.push_str(&unescaped);
                }
                (Some(_), Event::CData(content)) if in_datum => {
                    text.push_str(&String::from_utf8_lossy(&content.into_inner()));
                }
                (Some(list), Event::End(_)) => {
                    if names.len() == list {
                        // </DataList>
                        break;
                    }
                    names.pop();
                    if names.len() == list && in_datum {
                        in_datum = false;
                        emit(&text, &mut count)?;
                        text.clear();
                    }
                }
                (_, Event::Eof) => break,
                _ => {}
            }
        }
        Ok(count)
    }
}

/// Path of the innermost element, below the root: `Record1/Axes/CX` for
/// `[ISO5436_2, Record1, Axes, CX]`.
fn path_of(stack: &[String]) -> String {
    stack.get(1..).unwrap_or_default().join("/")
}

#[cfg(test)]
mod tests {
    use super::*;

    const XML: &str = "\u{feff}<?xml version=\"1.0\"?>\n<p:ISO5436_2 xmlns:p=\"urn:x\">\
        <Record1><FeatureType> SUR </FeatureType><Axes><CZ><Offset/><p:Increment>1e-3</p:Increment>\
        </CZ></Axes></Record1><Record2><Comment>a &amp; b<!-- note --> c</Comment></Record2>\
        <Record3><DataList><Datum>1</Datum><Datum/><Datum> 2;3 </Datum><Datum>4</Datum></DataList>\
        </Record3></p:ISO5436_2>";

    #[test]
    fn leaves_are_found_by_local_path() {
        let xml = xml_text(XML.as_bytes()).unwrap();
        let document = Document::parse(xml).unwrap();
        assert_eq!(document.text("Record1/FeatureType"), Some("SUR"));
        assert_eq!(document.text("Record1/Axes/CZ/Increment"), Some("1e-3"));
        assert_eq!(document.text("Record1/Axes/CZ/Offset"), Some(""));
        assert_eq!(document.text("Record2/Comment"), Some("a & b c"));
        assert!(document.has("Record1/Axes"));
        assert!(!document.has("Record4"));
        // Datum texts are not collected in the first pass.
        assert_eq!(document.text("Record3/DataList/Datum"), None);
    }

    #[test]
    fn point_list_is_walked_in_order_with_empty_points() {
        let xml = xml_text(XML.as_bytes()).unwrap();
        let document = Document::parse(xml).unwrap();
        let mut seen = Vec::new();
        let count = document
            .for_each_datum(3, |index, text| {
                seen.push((index, text.to_string()));
                Ok(())
            })
            .unwrap();
        assert_eq!(count, 4);
        assert_eq!(
            seen,
            vec![
                (0, "1".to_string()),
                (1, String::new()),
                (2, "2;3".to_string())
            ]
        );
    }

    #[test]
    fn malformed_xml_is_an_error() {
        assert!(Document::parse("<a><b></a>").is_err());
        assert!(Document::parse("").is_err());
        assert!(xml_text(b"\xFF\xFEa\0").is_err());
        assert!(xml_text(b"\xC3\x28").is_err());
    }
}
