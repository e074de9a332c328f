//! The `dracostem` command-line tool.

fn main() {
    eprintln!("dracostem: no command yet");
    std::process::exit(2);
}
