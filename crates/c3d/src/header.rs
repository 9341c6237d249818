//! The header block (C3D user guide, "The header section"): 256 16-bit words in the first
//! 512-byte block. Word `n` (1-based, as in the guide) is at byte offset `2 (n − 1)`.

use crate::processor::Processor;

/// Maximum number of events the header holds.
pub const HEADER_EVENTS: usize = 18;

/// An event of the header's event section (words 150–234).
#[derive(Clone, Debug, PartialEq)]
pub struct HeaderEvent {
    /// Time in seconds from the start of the trial.
    pub time: f32,
    /// Whether the event is displayed (its display flag is 1).
    pub display: bool,
    /// Its label (up to 4 characters).
    pub label: String,
}

/// The header's fields, decoded with the file's processor format.
#[derive(Clone, Debug, PartialEq)]
pub struct Header {
    /// Word 1, low byte: block number (1-based) of the first parameter block.
    pub parameter_block: u8,
    /// Word 2: number of 3D points.
    pub n_points: u16,
    /// Word 3: analog measurements a 3D frame (channels × samples a frame).
    pub n_analog_words: u16,
    /// Word 4: first frame number (1-based).
    pub first_frame: u16,
    /// Word 5: last frame number.
    pub last_frame: u16,
    /// Word 6: maximum interpolation gap, in frames.
    pub max_gap: u16,
    /// Words 7–8: the 3D scale factor (negative: float storage).
    pub scale: f32,
    /// Word 9: block number (1-based) of the first data block.
    pub data_block: u16,
    /// Word 10: analog samples a 3D frame.
    pub analog_per_frame: u16,
    /// Words 11–12: the 3D frame rate (Hz).
    pub frame_rate: f32,
    /// Word 148: 12345 when the file has a label and range section.
    pub label_range_key: u16,
    /// Word 149: block of the label and range section.
    pub label_range_block: u16,
    /// Word 150: 12345 when events have 4-character labels.
    pub event_key: u16,
    /// Word 151 as stored: the number of header events (valid from 0 to 18).
    pub event_count: i16,
    /// The events of the header.
    pub events: Vec<HeaderEvent>,
}

impl Header {
    /// Decodes the 512-byte header block with the processor of the parameter section.
    ///
    /// An event count outside 0..=18 gives no events (the reader warns, see
    /// [`Header::event_count`]).
    pub fn parse(b: &[u8; 512], p: Processor) -> Header {
        let w = |n: usize| p.u16([b[2 * (n - 1)], b[2 * (n - 1) + 1]]);
        let f = |n: usize| {
            let o = 2 * (n - 1);
            p.f32_single([b[o], b[o + 1], b[o + 2], b[o + 3]])
        };
        let event_count = p.i16([b[300], b[301]]);
        let n_events = usize::try_from(event_count)
            .ok()
            .filter(|&n| n <= HEADER_EVENTS)
            .unwrap_or(0);
        let events = (0..n_events)
            .map(|i| {
                let o = 304 + 4 * i;
                let time = p.f32_single([b[o], b[o + 1], b[o + 2], b[o + 3]]);
                let label = crate::parameter::trim(&b[396 + 4 * i..400 + 4 * i]);
                HeaderEvent {
                    time,
                    display: b[376 + i] == 1,
                    label,
                }
            })
            .collect();
        Header {
            parameter_block: b[0],
            n_points: w(2),
            n_analog_words: w(3),
            first_frame: w(4),
            last_frame: w(5),
            max_gap: w(6),
            scale: f(7),
            data_block: w(9),
            analog_per_frame: w(10),
            frame_rate: f(11),
            label_range_key: w(148),
            label_range_block: w(149),
            event_key: w(150),
            event_count,
            events,
        }
    }

    /// Encodes the header as an Intel block (the writer's format).
    pub(crate) fn to_intel(&self) -> [u8; 512] {
        let mut b = [0u8; 512];
        let mut put = |n: usize, v: u16| b[2 * (n - 1)..2 * n].copy_from_slice(&v.to_le_bytes());
        put(2, self.n_points);
        put(3, self.n_analog_words);
        put(4, self.first_frame);
        put(5, self.last_frame);
        put(6, self.max_gap);
        put(9, self.data_block);
        put(10, self.analog_per_frame);
        put(148, self.label_range_key);
        put(149, self.label_range_block);
        put(150, self.event_key);
        put(151, self.events.len().min(HEADER_EVENTS) as u16);
        b[0] = self.parameter_block;
        b[1] = 0x50;
        b[12..16].copy_from_slice(&self.scale.to_le_bytes());
        b[20..24].copy_from_slice(&self.frame_rate.to_le_bytes());
        for (i, e) in self.events.iter().take(HEADER_EVENTS).enumerate() {
            b[304 + 4 * i..308 + 4 * i].copy_from_slice(&e.time.to_le_bytes());
            b[376 + i] = u8::from(e.display);
            let mut l = [b' '; 4];
            for (d, s) in l.iter_mut().zip(e.label.bytes()) {
                *d = s;
            }
            b[396 + 4 * i..400 + 4 * i].copy_from_slice(&l);
        }
        b
    }
}
