fn main() {
    eprintln!("mlemp-server: not built yet");
    std::process::exit(2);
}
