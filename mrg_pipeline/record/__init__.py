"""The episode file: protobuf messages, topic names, the MCAP writer and the recovering reader."""
