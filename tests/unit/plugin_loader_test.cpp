// SPDX-License-Identifier: BSD-3-Clause
// The plugin ABI: the reference model loads by name; bad libraries are clear errors naming the file.
#include "parmg/model/plugin_loader.hpp"

#include <cstdlib>
#include <filesystem>

#include <gtest/gtest.h>

#include "parmg/core/error.hpp"

namespace parmg {
namespace {

const std::filesystem::path kTestPlugins = PARMG_TEST_PLUGIN_DIR;

void ExpectLoadError(const std::filesystem::path& path, const std::string& phrase) {
  try {
    LoadPlugin(path);
    ADD_FAILURE() << path << " loaded";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path.filename().string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(phrase), std::string::npos) << e.what();
  }
}

TEST(PluginLoader, TheReferenceModelLoadsByNameThroughTheAbi) {
  const LoadedPlugin& plugin = LoadPluginByName("radar_ism");
  EXPECT_EQ(std::string(plugin.entry->name), "radar_ism");
  EXPECT_EQ(plugin.entry->abi_version, kSensorModelAbiVersion);
  EXPECT_EQ(plugin.path.filename(), "libparmg_radar_ism.so");
  EXPECT_EQ(&LoadPlugin(plugin.path), &plugin);  // loaded once, never unloaded
  const auto model = CreateModel(plugin, ModelParams{});
  EXPECT_GT(model->Grid().azimuth_bins, 0U);
  bool listed = false;
  for (const PluginListing& p : ListPlugins()) {  // what `parmg plugins` lists
    ASSERT_NE(p.plugin, nullptr) << p.error;
    listed |= std::string(p.plugin->entry->name) == "radar_ism";
  }
  EXPECT_TRUE(listed);
}

TEST(PluginLoader, BadLibrariesAreClearErrors) {
  ExpectLoadError(kTestPlugins / "libparmg_missing.so", "plugin library not found");
  ExpectLoadError(kTestPlugins / "libparmg_no_entry.so", "no 'parmg_sensor_model_plugin_v1' symbol");
  ExpectLoadError(kTestPlugins / "libparmg_bad_abi.so", "plugin ABI version 999, this host needs 1");
  ExpectLoadError(kTestPlugins, "is a directory");
  ExpectLoadError(std::filesystem::path(PARMG_FIXTURES_DIR) / "nuscenes_radar/README.md", "cannot load plugin library");
}

TEST(PluginLoader, AThrowingConstructorNamesThePluginModelAndKey) {
  const LoadedPlugin& plugin = LoadPlugin(kTestPlugins / "libparmg_throwing.so");
  ModelParams params("sensor_model.params");
  params.SetNumbers("gain", {0.0});
  try {
    CreateModel(plugin, params);
    FAIL();
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("libparmg_throwing.so: model 'throwing' rejected its params: sensor_model.params.gain: must be "
                        "positive"),
              std::string::npos)
        << what;
  }
  params.SetNumbers("gain", {2.0});
  EXPECT_NO_THROW(CreateModel(plugin, params));
}

TEST(PluginLoader, UnknownNameListsTheSearchPath) {
  ::setenv("PARMG_PLUGIN_PATH", kTestPlugins.c_str(), 1);
  EXPECT_EQ(std::string(LoadPluginByName("throwing").entry->name), "throwing");  // found through the variable
  try {
    LoadPluginByName("nonexistent");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("sensor model 'nonexistent': no libparmg_nonexistent.so"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find(kTestPlugins.string()), std::string::npos) << e.what();
  }
  ::unsetenv("PARMG_PLUGIN_PATH");
}

}  // namespace
}  // namespace parmg
