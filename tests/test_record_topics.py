"""The topic table of DESIGN §8."""

from __future__ import annotations

from mrg_pipeline.record import topics


def test_small_topics_are_all_but_images() -> None:
    assert topics.IMAGE_TOPICS == {"/camera/color", "/camera/depth"}
    assert topics.SMALL_TOPICS | topics.IMAGE_TOPICS == topics.ALL_TOPICS
    assert not topics.SMALL_TOPICS & topics.IMAGE_TOPICS
    assert topics.SCORING_TOPICS <= topics.SMALL_TOPICS


def test_schema_table() -> None:
    assert len(topics.SCHEMAS) == 15
    assert topics.SCHEMAS["/robot_description"] == "std_msgs/msg/String"
    assert topics.SCHEMAS["/camera/depth"] == "foxglove.RawImage"
    assert topics.SCHEMAS["/gt/mrg"] == topics.SCHEMAS["/mrg/graph"] == "mrg.Graph"
    assert all(s.startswith(("mrg.", "foxglove.", "std_msgs/")) for s in topics.SCHEMAS.values())
    assert topics.is_image_topic("/camera/color") and not topics.is_image_topic("/tf")
