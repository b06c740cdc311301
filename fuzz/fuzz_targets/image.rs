//! The texture image decoder (PPM/PNG/JPEG) on arbitrary bytes.

fn main() {
    afl::fuzz!(|data: &[u8]| {
        let _ = raystage_textures::image::ImageData::decode(data);
    });
}
