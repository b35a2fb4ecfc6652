//! The GPU viewport: [`straight`] rasterizes the straight view (colour and depth) with the
//! CPU renderer's shading, and [`march`] bends each pixel's ray through the field over it
//! (thesis ch. 5). The CPU renderer is the fallback where there is no adapter.

mod common;
pub mod march;
pub mod straight;

pub use march::{GpuField, Job, March, MarchError};
pub use straight::{GpuWorld, Raster, StraightView};

#[cfg(test)]
mod tests {
    #[test]
    fn the_shaders_are_valid_wgsl() {
        for source in [super::march::MARCH_WGSL, super::straight::STRAIGHT_WGSL] {
            let module = naga::front::wgsl::parse_str(source)
                .unwrap_or_else(|e| panic!("{}", e.emit_to_string(source)));
            naga::valid::Validator::new(
                naga::valid::ValidationFlags::all(),
                naga::valid::Capabilities::all(),
            )
            .validate(&module)
            .unwrap_or_else(|e| panic!("{}", e.emit_to_string(source)));
        }
    }
}
