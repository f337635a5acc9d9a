//! A minimal SVG writer: the document frame, escaped text and number
//! formatting. Layout never asks for font metrics: text is placed by its
//! anchor (`text-anchor`, `dominant-baseline`) and the viewer's generic
//! `sans-serif` font does the rest, so a machine without fonts renders the
//! same document.

use std::fmt::{self, Write as _};

/// An SVG document being written.
pub(crate) struct Svg {
    buf: String,
}

/// Horizontal anchor of a text element.
#[derive(Clone, Copy)]
pub(crate) enum Anchor {
    Start,
    Middle,
    End,
}

impl Anchor {
    fn as_str(self) -> &'static str {
        match self {
            Anchor::Start => "start",
            Anchor::Middle => "middle",
            Anchor::End => "end",
        }
    }
}

impl Svg {
    /// Opens a `width` × `height` px document with an accessible `<title>`
    /// and a white background (so it reads the same on a dark page).
    pub(crate) fn new(width: u32, height: u32, title: &str) -> Self {
        let mut svg = Svg {
            buf: String::with_capacity(64 * 1024),
        };
        svg.raw(format_args!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width}\" height=\"{height}\" \
             viewBox=\"0 0 {width} {height}\" font-family=\"sans-serif\" font-size=\"12\">\n\
             <title>{}</title>\n\
             <rect class=\"background\" x=\"0\" y=\"0\" width=\"{width}\" height=\"{height}\" fill=\"#ffffff\"/>\n",
            escape(title)
        ));
        svg
    }

    /// Appends formatted markup as is (the caller escapes any text in it).
    pub(crate) fn raw(&mut self, args: fmt::Arguments<'_>) {
        self.buf
            .write_fmt(args)
            .expect("writing to a String cannot fail");
    }

    /// A text element; `class` lets tests and style sheets find it.
    pub(crate) fn text(
        &mut self,
        x: f64,
        y: f64,
        anchor: Anchor,
        class: &str,
        extra: &str,
        content: &str,
    ) {
        self.raw(format_args!(
            "<text class=\"{class}\" x=\"{}\" y=\"{}\" text-anchor=\"{}\" {extra}>{}</text>\n",
            px(x),
            px(y),
            anchor.as_str(),
            escape(content)
        ));
    }

    /// A straight line segment.
    pub(crate) fn line(&mut self, (x0, y0): (f64, f64), (x1, y1): (f64, f64), style: &str) {
        self.raw(format_args!(
            "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" {style}/>\n",
            px(x0),
            px(y0),
            px(x1),
            px(y1)
        ));
    }

    /// Closes the document.
    pub(crate) fn finish(mut self) -> String {
        self.buf.push_str("</svg>\n");
        self.buf
    }
}

/// A pixel coordinate with one decimal: finer than any screen, and it keeps
/// long polylines short.
pub(crate) fn px(v: f64) -> Px {
    Px(v)
}

/// Display wrapper of [`px`].
pub(crate) struct Px(f64);

impl fmt::Display for Px {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let r = (self.0 * 10.0).round() / 10.0;
        // `-0.0` would print as "-0".
        write!(f, "{}", if r == 0.0 { 0.0 } else { r })
    }
}

/// Escapes the five XML special characters of text and attribute values.
pub(crate) fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            // Control characters other than tab/newline are not allowed in XML 1.0.
            c if c.is_control() && c != '\t' && c != '\n' => {}
            c => out.push(c),
        }
    }
    out
}

/// `text` cut to at most `chars` characters, an ellipsis marking the cut.
pub(crate) fn shortened(text: &str, chars: usize) -> String {
    if text.chars().count() > chars {
        text.chars()
            .take(chars.saturating_sub(1))
            .chain(['…'])
            .collect()
    } else {
        text.to_string()
    }
}

/// Typographic form of a unit: `m/s^2` becomes `m/s²`.
pub(crate) fn pretty_unit(unit: &str) -> String {
    unit.replace("^2", "²").replace("^3", "³")
}

/// `10` to the power `e` in superscript digits, e.g. `×10⁻⁴`.
pub(crate) fn power_of_ten(e: i32) -> String {
    const SUPERSCRIPT: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let mut s = String::from("×10");
    if e < 0 {
        s.push('⁻');
    }
    for d in e.unsigned_abs().to_string().bytes() {
        s.push(SUPERSCRIPT[usize::from(d - b'0')]);
    }
    s
}

/// A number with a typographic minus sign.
pub(crate) fn signed(s: String) -> String {
    s.replace('-', "−")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_markup_and_drops_control_characters() {
        assert_eq!(escape("a<b & \"c\"\u{7}"), "a&lt;b &amp; &quot;c&quot;");
    }

    #[test]
    fn pixel_coordinates_have_one_decimal_and_no_negative_zero() {
        assert_eq!(px(12.345).to_string(), "12.3");
        assert_eq!(px(-0.01).to_string(), "0");
        assert_eq!(px(7.0).to_string(), "7");
    }

    #[test]
    fn long_text_is_cut_with_an_ellipsis() {
        assert_eq!(shortened("HSLM-A1", 7), "HSLM-A1");
        assert_eq!(shortened("HSLM-A10", 7), "HSLM-A…");
    }

    #[test]
    fn powers_of_ten_use_superscripts() {
        assert_eq!(power_of_ten(-4), "×10⁻⁴");
        assert_eq!(power_of_ten(12), "×10¹²");
    }
}
