//! The font of every PNG plot the project draws (plotters keeps registered fonts per process, so one process
//! that draws both the suite's and the calibration's plots registers it once, here).

use std::sync::OnceLock;

use plotters::style::FontStyle;

/// The font the plots use (Debian `fonts-dejavu-core`); `FMU_TOOLS_FONT` names another TTF file.
pub const FONT_PATH: &str = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";

/// Registers the plot font once per process; `Err` says why plots have no text.
pub fn register() -> Result<(), &'static str> {
    static FONT: OnceLock<Result<(), String>> = OnceLock::new();
    FONT.get_or_init(|| {
        let path = std::env::var("FMU_TOOLS_FONT").unwrap_or_else(|_| FONT_PATH.to_string());
        let bytes = std::fs::read(&path).map_err(|e| {
            format!("plots drawn without text: cannot read the font {path} ({e}); install fonts-dejavu-core")
        })?;
        // plotters keeps fonts for the whole process; the font is read once, so leaking it is bounded.
        let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
        plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
            .map_err(|_| format!("plots drawn without text: {path} is not a usable TrueType font"))
    })
    .as_ref()
    .map_err(String::as_str)
    .copied()
}
