//! The thesis's controllers (filled by the coordinate-runtime issue).
