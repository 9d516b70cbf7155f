//! `landsim`: the command-line interface.

fn main() {
    println!("landsim");
}
