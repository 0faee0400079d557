//! Lenient URDF reading: the elements plume never uses are blanked out before the URDF
//! crate sees the file, so that nothing outside the dynamics can make a robot file
//! unreadable (a `<texture />` without a filename, a vendor's `<gazebo>` block, an
//! unusual `<sensor>`). Offsets are kept, so errors are placed on the blanked text. What plume simulates — links' `<inertial>`s and `<joint>`s —
//! is read as strictly as before.

use quick_xml::events::Event;
use quick_xml::Reader;

/// Elements that never affect the dynamics, at any depth: geometry, appearance and
/// the simulator- or hardware-specific extensions of ROS tools.
const UNUSED: [&[u8]; 6] = [
    b"visual",
    b"collision",
    b"material",
    b"gazebo",
    b"transmission",
    b"sensor",
];

/// `text` with every [`UNUSED`] element and every comment replaced by blanks of the
/// same length (line breaks kept), so that byte offsets and line numbers still point
/// into the file as written, and an element inside one (a `<joint>` of a
/// `<transmission>`) is never taken for the robot's own. Fails with the XML parser's message and the byte offset where it stopped
/// when `text` is not well-formed XML.
pub(crate) fn without_unused_elements(text: &str) -> Result<String, (usize, String)> {
    let mut reader = Reader::from_str(text);
    let mut blank: Vec<(usize, usize)> = Vec::new();
    loop {
        let start = reader.buffer_position() as usize;
        let event = reader
            .read_event()
            .map_err(|e| (reader.error_position() as usize, e.to_string()))?;
        match event {
            Event::Start(e) if UNUSED.contains(&e.local_name().as_ref()) => {
                let name = e.name().as_ref().to_vec();
                reader
                    .read_to_end(quick_xml::name::QName(&name))
                    .map_err(|e| (reader.error_position() as usize, e.to_string()))?;
                blank.push((start, reader.buffer_position() as usize));
            }
            Event::Empty(e) if UNUSED.contains(&e.local_name().as_ref()) => {
                blank.push((start, reader.buffer_position() as usize));
            }
            // A commented-out element must not be found where errors are placed.
            Event::Comment(_) => blank.push((start, reader.buffer_position() as usize)),
            Event::Eof => break,
            _ => {}
        }
    }
    let mut out = text.as_bytes().to_vec();
    for (from, to) in blank {
        for b in &mut out[from..to] {
            if *b != b'\n' {
                *b = b' ';
            }
        }
    }
    // Every byte of a blanked element became a space, and elements begin and end on
    // ASCII markup: still UTF-8.
    String::from_utf8(out).map_err(|e| (0, e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unused_elements_become_blanks_and_keep_the_lines() {
        let text = "<robot name=\"r\">\n  <material name=\"m\">\n    <texture />\n  </material>\n  <link name=\"a\"><visual><geometry/></visual></link>\n</robot>\n";
        let kept = without_unused_elements(text).unwrap();
        assert_eq!(kept.len(), text.len());
        assert_eq!(kept.lines().count(), text.lines().count());
        assert!(!kept.contains("material") && !kept.contains("visual"));
        assert!(kept.contains("<link name=\"a\">") && kept.contains("</link>"));
    }

    #[test]
    fn malformed_xml_is_an_error() {
        let (at, err) = without_unused_elements("<robot><link></robot>").unwrap_err();
        assert!(at > 0 && err.contains("link"), "{at}: {err}");
    }
}
