root: ${project_root:}
shared: ${project_root:}/../shared
cache_dir: ${project_root:}/.cache
output_dir: ${project_root:}/outputs
