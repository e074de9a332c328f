//! Writes the epidermis-only derivative of a label image (every cell that does not touch
//! the background set to the background, `image::derive::epidermis_only`), to try the
//! reconstruction of surface-only segmentations on real data.
//!
//! Usage: `cargo run --release --example epidermis_only -- IMAGE OUT.inr[.gz]`

use dracostem::image::derive::epidermis_only;
use dracostem::image::inr::write_inr;
use dracostem::image::{LoadOptions, load};

fn main() -> dracostem::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [input, output] = args.as_slice() else {
        eprintln!("usage: epidermis_only IMAGE OUT.inr[.gz]");
        std::process::exit(2);
    };
    let volume = load(input, &LoadOptions::default())?;
    let shell = epidermis_only(&volume);
    write_inr(&shell, std::path::Path::new(output))?;
    println!(
        "{input}: {} cells, {} in the epidermis -> {output}",
        volume.cell_count(),
        shell.cell_count()
    );
    Ok(())
}
