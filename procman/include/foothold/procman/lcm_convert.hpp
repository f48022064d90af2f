// Between the bot_procman wire types and the library's structs. Decoding checks what the
// LCM decoder cannot (array sizes against their counts, signal numbers, finite times) and
// throws foothold::InvalidInput naming the field, so LcmNode drops a bad message with one line.
#pragma once

#include <bot_procman/info2_t.hpp>
#include <bot_procman/orders2_t.hpp>

#include <string>
#include <vector>

#include "foothold/procman/deputy_core.hpp"
#include "foothold/procman/reconciler.hpp"
#include "foothold/procman/sheriff_model.hpp"

namespace foothold::procman {

bot_procman::command2_t to_lcm(const CommandSpec& spec);
CommandSpec from_lcm(const bot_procman::command2_t& cmd);

std::vector<Order> orders_from_lcm(const bot_procman::orders2_t& msg);
bot_procman::orders2_t orders_to_lcm(const std::string& host, const std::string& sheriff_name,
                                     const std::vector<Order>& orders, int64_t utime);

bot_procman::info2_t info_to_lcm(const std::string& host, const HostReport& report, int64_t utime);
DeputyReport info_from_lcm(const bot_procman::info2_t& msg);

}  // namespace foothold::procman
