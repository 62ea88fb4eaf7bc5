//! Drawing the skeleton: a camera projection, a braille/ASCII view for any
//! terminal and a raster view for image protocols and image encoders.

pub mod braille;
pub mod camera;
pub mod props;
pub mod raster;
