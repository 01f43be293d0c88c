# The correspondences behind one estimated T_target_source.
Header header            # stamp of the source frame; frame_id = target frame
string source_frame_id
Correspondence[] correspondences
