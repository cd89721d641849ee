# snow/version.h from the project version; installed with the other headers.
version_parts = meson.project_version().split('.')
version_conf = configuration_data()
version_conf.set('SNOW_VERSION_MAJOR', version_parts[0].to_int())
version_conf.set('SNOW_VERSION_MINOR', version_parts[1].to_int())
version_conf.set('SNOW_VERSION_PATCH', version_parts[2].to_int())
version_conf.set('SNOW_VERSION_STRING', meson.project_version())
version_h = configure_file(input: 'version.h.in', output: 'version.h', configuration: version_conf,
  install: true, install_dir: get_option('includedir') / 'snow', install_tag: 'devel')
