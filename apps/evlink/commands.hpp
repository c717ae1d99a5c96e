// Sub-commands of the evlink command line. Each add_*_command registers one CLI11 subcommand
// whose callback does the work; errors are thrown as evlink::Error and reported by main().
#pragma once

namespace CLI {
class App;
}

namespace evlink::cli {

void add_info_command(CLI::App& app);
void add_convert_command(CLI::App& app);
void add_decode_command(CLI::App& app);
#ifdef EVLINK_HAVE_SIM
void add_render_command(CLI::App& app);
#endif

}  // namespace evlink::cli
