//! The bundled plot font (DejaVu Sans, in `assets/`), so that every figure of every tool is
//! drawn with the same glyphs, on a machine without system fonts too.

use std::sync::Once;

/// The font family name under which the bundled font is registered.
pub const FONT: &str = "sans-serif";

/// Registers the bundled font with plotters (once per process).
pub fn init_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let bytes: &'static [u8] = include_bytes!("../assets/DejaVuSans.ttf");
        // The bundled font is valid; registration cannot fail for it.
        let _ = plotters::style::register_font(FONT, plotters::style::FontStyle::Normal, bytes);
    });
}
