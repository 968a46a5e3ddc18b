//! Generates the Amiga's gRPC messages and EventService stubs from proto/ with protox, a
//! pure-Rust protobuf compiler: building furrow needs no system `protoc`.

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let protos = ["proto/farm_ng_core.proto", "proto/amiga.proto"];
    for proto in protos {
        println!("cargo:rerun-if-changed={proto}");
    }
    let descriptors = protox::compile(protos, ["proto"])?;
    tonic_prost_build::configure().compile_fds(descriptors)?;
    Ok(())
}
