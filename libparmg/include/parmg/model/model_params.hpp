// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace parmg {

/// The `params:` block of a sensor model's config, flattened: "a.b" keys, each a list of numbers
/// or a string. Typed getters throw std::invalid_argument naming the key; every key a model
/// does not read is an error (CheckAllUsed), so a typo never passes silently. The getters record
/// which keys were read, so one ModelParams must not be read from two threads at once.
class ModelParams {
 public:
  ModelParams() = default;
  explicit ModelParams(std::string context) : context_(std::move(context)) {}

  void SetNumbers(const std::string& key, std::vector<double> values) { numbers_[key] = std::move(values); }
  void SetString(const std::string& key, std::string value) { strings_[key] = std::move(value); }

  [[nodiscard]] bool Has(const std::string& key) const { return numbers_.count(key) + strings_.count(key) > 0; }

  /// Every entry, for reports (summary.json records the params a run used).
  [[nodiscard]] const std::map<std::string, std::vector<double>>& numbers() const { return numbers_; }
  [[nodiscard]] const std::map<std::string, std::string>& strings() const { return strings_; }

  /// A number; 'fallback' if the key is absent.
  double Number(const std::string& key, double fallback) const {
    const auto it = numbers_.find(key);
    if (it == numbers_.end()) {
      if (strings_.count(key) > 0) Throw(key, "must be a number");
      return fallback;
    }
    used_.insert(key);
    if (it->second.size() != 1) Throw(key, "must be one number, got a list of " + std::to_string(it->second.size()));
    return it->second.front();
  }

  /// A list of numbers; 'fallback' if the key is absent.
  std::vector<double> Numbers(const std::string& key, std::vector<double> fallback) const {
    const auto it = numbers_.find(key);
    if (it == numbers_.end()) {
      if (strings_.count(key) > 0) Throw(key, "must be a list of numbers");
      return fallback;
    }
    used_.insert(key);
    return it->second;
  }

  /// A string; 'fallback' if the key is absent.
  std::string String(const std::string& key, std::string fallback) const {
    const auto it = strings_.find(key);
    if (it == strings_.end()) {
      if (numbers_.count(key) > 0) Throw(key, "must be a string");
      return fallback;
    }
    used_.insert(key);
    return it->second;
  }

  /// Throws naming the first key nobody read.
  void CheckAllUsed() const {
    for (const auto& [key, value] : numbers_) {
      if (used_.count(key) == 0) Throw(key, "is not a parameter of this model");
    }
    for (const auto& [key, value] : strings_) {
      if (used_.count(key) == 0) Throw(key, "is not a parameter of this model");
    }
  }

  [[noreturn]] void Throw(const std::string& key, const std::string& what) const {
    throw std::invalid_argument((context_.empty() ? "" : context_ + ".") + key + ": " + what);
  }

 private:
  std::string context_;
  std::map<std::string, std::vector<double>> numbers_;
  std::map<std::string, std::string> strings_;
  mutable std::set<std::string> used_;
};

}  // namespace parmg
