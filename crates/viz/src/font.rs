//! A tiny 5x7 bitmap font for the snapshot labels (digits, a few letters and signs).

/// Glyph rows, top to bottom; bit 4 is the leftmost pixel. Unknown characters draw as blank.
pub(crate) fn glyph(c: char) -> [u8; 7] {
    match c {
        '0' => [0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E],
        '1' => [0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E],
        '2' => [0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F],
        '3' => [0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E],
        '4' => [0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02],
        '5' => [0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E],
        '6' => [0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E],
        '7' => [0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08],
        '8' => [0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E],
        '9' => [0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C],
        '.' => [0x00, 0x00, 0x00, 0x00, 0x00, 0x0C, 0x0C],
        '-' => [0x00, 0x00, 0x00, 0x1F, 0x00, 0x00, 0x00],
        ':' => [0x00, 0x0C, 0x0C, 0x00, 0x0C, 0x0C, 0x00],
        '=' => [0x00, 0x00, 0x1F, 0x00, 0x1F, 0x00, 0x00],
        's' => [0x00, 0x00, 0x0E, 0x10, 0x0E, 0x01, 0x1E],
        't' => [0x08, 0x08, 0x1C, 0x08, 0x08, 0x09, 0x06],
        'D' => [0x1C, 0x12, 0x11, 0x11, 0x11, 0x12, 0x1C],
        'E' => [0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F],
        'F' => [0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x10],
        'L' => [0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1F],
        _ => [0; 7],
    }
}

/// Width in pixels of `text` drawn at integer `scale` (6 columns per character, 1 of spacing).
pub(crate) fn text_width(text: &str, scale: usize) -> usize {
    text.chars().count() * 6 * scale
}

/// Calls `put(x, y)` for every lit pixel of `text` with its top-left corner at (x0, y0).
pub(crate) fn draw_text(text: &str, x0: usize, y0: usize, scale: usize, mut put: impl FnMut(usize, usize)) {
    for (k, c) in text.chars().enumerate() {
        let g = glyph(c);
        for (row, bits) in g.iter().enumerate() {
            for col in 0..5 {
                if bits & (0x10 >> col) != 0 {
                    for dy in 0..scale {
                        for dx in 0..scale {
                            put(x0 + (k * 6 + col) * scale + dx, y0 + row * scale + dy);
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn digits_are_distinct_and_fit_five_columns() {
        let digits: Vec<[u8; 7]> = "0123456789".chars().map(glyph).collect();
        for (i, a) in digits.iter().enumerate() {
            assert!(a.iter().all(|r| *r < 0x20), "digit {i} wider than 5 px");
            assert!(a.iter().any(|r| *r != 0), "digit {i} blank");
            for (j, b) in digits.iter().enumerate().skip(i + 1) {
                assert_ne!(a, b, "digits {i} and {j} identical");
            }
        }
    }

    #[test]
    fn draw_text_counts_lit_pixels() {
        // '1' has 1+2+1+1+1+1+3 = 10 lit pixels; at scale 2 each is 4 pixels.
        let mut n = 0;
        draw_text("1", 0, 0, 2, |_, _| n += 1);
        assert_eq!(n, 40);
        assert_eq!(text_width("12.5", 2), 48);
    }
}
