//! `mcap_seed IN.mcap OUT.mcap [MAX_SAMPLES]`: rewrites a run's recording uncompressed,
//! in small chunks, with its metadata, `/wec/summary` and the first MAX_SAMPLES (default
//! 12) messages of `/wec/signals`: a small seed whose records the fuzzer can reach.
use std::io::Cursor;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let (Some(input), Some(output)) = (args.get(1), args.get(2)) else {
        return Err("usage: mcap_seed IN.mcap OUT.mcap [MAX_SAMPLES]".into());
    };
    let max: usize = args.get(3).map(|s| s.parse()).transpose()?.unwrap_or(12);
    let bytes = std::fs::read(input)?;
    let mut out = Cursor::new(Vec::new());
    let mut w = mcap::WriteOptions::new()
        .compression(None)
        .chunk_size(Some(1024))
        .create(&mut out)?;
    for r in mcap::read::LinearReader::new(&bytes)? {
        if let mcap::records::Record::Metadata(m) = r? {
            w.write_metadata(&m)?;
        }
    }
    let mut signals = 0;
    for m in mcap::MessageStream::new(&bytes)? {
        let m = m?;
        let keep = match m.channel.topic.as_str() {
            "/wec/signals" => {
                signals += 1;
                signals <= max
            }
            "/wec/summary" => true,
            _ => false,
        };
        if keep {
            w.write(&m)?;
        }
    }
    w.finish()?;
    drop(w);
    std::fs::write(output, out.into_inner())?;
    Ok(())
}
