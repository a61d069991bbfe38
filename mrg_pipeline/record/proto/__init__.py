"""The project's protobuf messages (package ``mrg``): ``mrg.proto`` and its generated ``mrg_pb2``."""
