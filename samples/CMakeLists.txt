# In-tree samples. thirdparty_segmenter is built out of tree against the installed SDK by the
# sdk_out_of_tree_plugin test (it is a complete project of its own), so only host_app is added here.
add_subdirectory(host_app)
